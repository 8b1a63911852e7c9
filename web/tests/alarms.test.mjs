// The alarm panel and the header's overall state against the real binary: the list is
// the server's, so an acknowledgement made on one console shows on every other, and the
// header's colour follows the overall state through an E-stop, its reset and the ack.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { launchBrowser, openPage, rest, screenshot, startServer } from './harness.mjs';

let server;
let browser;
before(async () => {
  server = await startServer();
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
  await server?.stop();
});

test('E-stop: the fault alarm is listed, the header says fault; reset and an ack on the server clear both', async () => {
  const { page, context, errors } = await openPage(browser, server.base);
  const other = await openPage(browser, server.base);
  await page.locator('#alarm-state[data-state="ok"]').waitFor({ timeout: 10_000 });
  assert.match(await page.locator('#alarm-list').innerText(), /no alarms/);

  await page.click('#estop');
  const alarm = page.locator('#alarm-list li[data-id="estop"]');
  await alarm.waitFor({ timeout: 10_000 });
  assert.equal(await alarm.getAttribute('data-severity'), 'fault');
  assert.equal(await alarm.getAttribute('data-state'), 'unack_active');
  assert.match(await alarm.innerText(), /E-stop/);
  assert.match(await alarm.innerText(), /active, unacknowledged/);
  assert.equal(await alarm.locator('.shelve').count(), 0, 'a fault offers no shelving');
  await page.locator('#alarm-state[data-state="fault"]').waitFor({ timeout: 5_000 });
  assert.equal(await page.locator('#alarm-state').innerText(), 'fault');
  // The second console sees the same alarm.
  await other.page.locator('#alarm-list li[data-id="estop"]').waitFor({ timeout: 5_000 });
  const server1 = await rest(server.base, 'GET', '/alarms');
  assert.equal(server1.body.state, 'fault');
  await screenshot(page, 'alarms-estopped');

  await page.locator('#fault-reset:not([disabled])').click();
  await page.locator('#alarm-list li[data-id="estop"][data-state="unack_rtn"]').waitFor({ timeout: 10_000 });
  await page.locator('#alarm-state[data-state="ok"]').waitFor({ timeout: 5_000 });
  assert.match(await alarm.innerText(), /cleared, unacknowledged/);

  // Acknowledged from the first console through the server: it leaves both lists.
  await alarm.locator('.ack').click();
  await page.locator('#alarm-list li[data-id="estop"]').waitFor({ state: 'detached', timeout: 5_000 });
  await other.page.locator('#alarm-list li[data-id="estop"]').waitFor({ state: 'detached', timeout: 5_000 });
  assert.match(await page.locator('#alarm-list').innerText(), /no alarms/);
  const server2 = await rest(server.base, 'GET', '/alarms');
  assert.deepEqual(server2.body, { state: 'ok', alarms: [] });
  await other.context.close();
  await context.close();
  assert.deepEqual(errors, []);
});

test('acknowledged elsewhere while active, the page shows it acknowledged; the reset then removes it', async () => {
  const { page, context, errors } = await openPage(browser, server.base);
  await page.click('#estop');
  const alarm = page.locator('#alarm-list li[data-id="estop"]');
  await alarm.waitFor({ timeout: 10_000 });
  const acked = await rest(server.base, 'POST', '/alarms/estop/ack');
  assert.equal(acked.status, 200);
  await page.locator('#alarm-list li[data-id="estop"][data-state="ack_active"]').waitFor({ timeout: 5_000 });
  assert.ok(await alarm.locator('.ack').isDisabled(), 'nothing left to acknowledge');
  assert.equal(await page.locator('#alarm-state').getAttribute('data-state'), 'fault', 'still active');
  await page.locator('#fault-reset:not([disabled])').click();
  await alarm.waitFor({ state: 'detached', timeout: 10_000 });
  await page.locator('#alarm-state[data-state="ok"]').waitFor({ timeout: 5_000 });
  await context.close();
  assert.deepEqual(errors, []);
});
