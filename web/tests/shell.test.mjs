// The page loads from the real binary, says the hardware is simulated, and goes live.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { launchBrowser, openPage, screenshot, startServer } from './harness.mjs';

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

test('first paint shows the simulated banner and a live stream', async () => {
  const { page, errors } = await openPage(browser, server.base);
  await page.locator('#sim-banner').waitFor({ state: 'visible' });
  await page.locator('#conn[data-state="open"]').waitFor({ timeout: 10_000 });
  await page.locator('#mode[data-mode="idle"]').waitFor({ timeout: 10_000 });
  assert.match(await page.locator('#sim-banner').innerText(), /SIMULATED/);
  assert.ok(await page.locator('#estop').isVisible());
  await screenshot(page, 'shell');
  assert.deepEqual(errors, []);
});
