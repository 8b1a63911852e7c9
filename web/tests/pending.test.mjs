// A command the console answers 202 (its handler outlived `--request-timeout-s`): the
// page says it was accepted with its outcome pending, follows `GET /requests/{id}`, and
// then shows the real outcome. The start is made to wait for real: another process holds
// the run database, so the run cannot be created before the deadline.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { holdDatabase, launchBrowser, openPage, rest, screenshot, startServer } from './harness.mjs';

let server;
let browser;
before(async () => {
  server = await startServer(['--request-timeout-s', '1']);
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
  await server?.stop();
});

test('a start answered 202 shows pending, then that it started', async () => {
  const { page } = await openPage(browser, server.base);
  await page.locator('#live-mode[data-mode="idle"]').waitFor({ timeout: 15_000 });
  const lock = await holdDatabase(server.db);
  try {
    const t0 = Date.now();
    await page.locator('#start-submit').click();
    const refusal = page.locator('#start-refusal');
    await page.locator('#start-refusal[data-kind="pending"]').waitFor({ timeout: 15_000 });
    assert.match(await refusal.innerText(), /start: accepted, outcome pending \(request \d+\)/);
    assert.match(await page.locator('#toast').innerText(), /accepted, outcome pending/);
    // Nothing says it started while it has not: the machine is still idle, the form
    // cannot send a second start.
    assert.equal(await page.locator('#live-mode').getAttribute('data-mode'), 'idle');
    assert.ok(await page.locator('#start-submit').isDisabled());
    console.log(`pending shown ${Date.now() - t0} ms after the click`);
    await screenshot(page, 'pending-start');
  } finally {
    await lock.release();
  }
  // Once the database is free the start goes on, and the page says how it ended.
  await page.locator('#start-refusal[data-kind="done"]').waitFor({ timeout: 30_000 });
  assert.match(await page.locator('#start-refusal').innerText(), /started: the console answered after its deadline/);
  await page.locator('#live-mode[data-mode="tracking"]').waitFor({ timeout: 30_000 });
  const status = await rest(server.base, 'GET', '/status');
  assert.ok(Number.isInteger(status.body.run_id), JSON.stringify(status.body));
  const stop = await rest(server.base, 'POST', '/observations/stop');
  assert.equal(stop.status, 200, JSON.stringify(stop.body));
});
