// The live view against the real binary: the machine's state, an observation started
// from the form that moves the hour angle and the charts and is stopped, a start the
// console refuses, whose reason the page shows word for word, and a source observed in
// a mode of its own.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { launchBrowser, openPage, raAtZenithNowDeg, rest, screenshot, startServer, waitFor } from './harness.mjs';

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

const points = (page, id) => page.locator(`#plot-${id}`).getAttribute('data-points').then(Number);
const headerHourAngle = async (page) => {
  const m = (await page.locator('#ha').innerText()).match(/-?\d+\.\d+/);
  return m ? Number(m[0]) : NaN;
};

test('idle: the panels are there, the form holds the paper track, the charts fill', async () => {
  const { page, context, errors } = await openPage(browser, server.base);
  await page.locator('#live-mode[data-mode="idle"]').waitFor({ timeout: 10_000 });
  assert.equal(await page.locator('#start-declination_deg').inputValue(), '30');
  assert.equal(await page.locator('#start-hour_angle_start_deg').inputValue(), '-8');
  assert.equal(await page.locator('#start-hour_angle_end_deg').inputValue(), '8');
  assert.equal(await page.locator('#start-feed_speed_mm_s').inputValue(), '5');
  assert.ok(await page.locator('#start-submit').isEnabled());
  assert.ok(await page.locator('#stop').isDisabled());
  assert.match(await page.locator('#stop').getAttribute('title'), /nothing is running/);
  assert.ok(await page.locator('#fault-reset').isDisabled());
  // The loop ticks while idle: the health panel counts, the lateness chart fills.
  await page.waitForFunction(() => Number(document.querySelector('[data-health="ticks"]')?.textContent) > 0);
  await page.waitForFunction(() => Number(document.querySelector('#plot-lateness')?.dataset.points) > 10);
  for (const id of ['position', 'pointing', 'legs', 'gains', 'lateness']) {
    assert.ok((await page.locator(`#plot-${id} canvas`).count()) > 0, `${id} chart drawn`);
  }
  // The specification lines are on the error charts.
  assert.ok(await page.locator('#plot-position [data-series="spec 4 mm"]').isVisible());
  assert.ok(await page.locator('#plot-pointing [data-series="spec 0.0667°"]').isVisible());
  await screenshot(page, 'live-idle');
  // The same page on a wall display: the panels keep their places.
  const wall = await browser.newContext({ viewport: { width: 2560, height: 1440 } });
  const big = await wall.newPage();
  await big.goto(server.base + '/');
  await big.waitForFunction(() => Number(document.querySelector('#plot-lateness')?.dataset.points) > 10);
  const box = await big.locator('#plot-position').boundingBox();
  assert.ok(box.width > 1200 && box.height > 250, `position chart ${box.width}×${box.height} on a wall display`);
  await screenshot(big, 'live-wall');
  await wall.close();
  await context.close();
  assert.deepEqual(errors, []);
});

test('an observation started from the form tracks: hour angle, progress and error charts advance; stop ends it', async () => {
  const { page, context, errors } = await openPage(browser, server.base);
  await page.locator('#live-mode[data-mode="idle"]').waitFor({ timeout: 10_000 });
  await page.fill('#start-hour_angle_start_deg', '-8');
  await page.fill('#start-hour_angle_end_deg', '-7.8');
  await page.fill('#start-feed_speed_mm_s', '5');
  await page.fill('#start-label', 'browser test');
  await page.click('#start-submit');
  await page.locator('#live-mode[data-mode="tracking"]').waitFor({ timeout: 15_000 });
  const status = (await rest(server.base, 'GET', '/status')).body;
  assert.equal(status.mode, 'tracking');
  const runId = status.run_id;
  // The label comes with the run's own record, fetched once the status names the run.
  await page.locator('#live-run', { hasText: `run ${runId} · browser test` }).waitFor({ timeout: 10_000 });
  assert.ok(await page.locator('#start-submit').isDisabled(), 'no second start while tracking');
  assert.ok(await page.locator('#stop').isEnabled());

  // The hour angle moves once the settle time is over: read it twice.
  await page.waitForFunction(() => /\d/.test(document.querySelector('#ha')?.textContent ?? ''));
  const h1 = await headerHourAngle(page);
  const p1 = await points(page, 'position');
  await page.waitForFunction(
    (h) => {
      const m = (document.querySelector('#ha')?.textContent ?? '').match(/-?\d+\.\d+/);
      return m && Number(m[0]) > h + 0.002;
    },
    h1,
    { timeout: 20_000 },
  );
  const h2 = await headerHourAngle(page);
  assert.ok(h2 > h1, `hour angle ${h1} → ${h2}`);
  assert.ok(h2 <= -7.8 + 1e-9, `within the track: ${h2}`);
  assert.ok(Number(await page.locator('#live-ha').innerText()) > h1, 'the live panel shows it too');
  // Progress along the track, from the start and end the form sent.
  await page.waitForFunction(() => parseFloat(document.querySelector('#live-progress')?.textContent ?? '') > 0);
  // The error charts gain points and show measured values.
  const p2 = await points(page, 'position');
  assert.ok(p2 > p1, `position chart points ${p1} → ${p2}`);
  assert.ok((await points(page, 'pointing')) > 0);
  const feedErr = await page.locator('#plot-position [data-series="feed |e|"] .num').innerText();
  assert.ok(Number.isFinite(Number(feedErr)), `feed error readout ${feedErr}`);
  await page.evaluate(() => window.scrollTo(0, 0));
  await screenshot(page, 'live-tracking');

  await page.click('#stop');
  await page.locator('#live-mode[data-mode="idle"]').waitFor({ timeout: 15_000 });
  assert.ok(await page.locator('#stop').isDisabled());
  // The run's record is closed just after the loop goes idle, once its last chunk is stored.
  const run = await waitFor(`run ${runId} to close`, async () => {
    const r = (await rest(server.base, 'GET', `/runs/${runId}`)).body;
    return r.outcome !== 'running' && r;
  });
  assert.equal(run.outcome, 'stopped');
  assert.equal(run.label, 'browser test');
  assert.equal(run.parameters.hour_angle_end_deg, -7.8);
  await context.close();
  assert.deepEqual(errors, []);
});

test('the console refuses a start: its reason appears on the page as it sent it', async () => {
  const { page, context, errors } = await openPage(browser, server.base);
  await page.locator('#live-mode[data-mode="idle"]').waitFor({ timeout: 10_000 });
  // A malformed number is caught on the page: marked, and the start says why not.
  await page.fill('#start-declination_deg', '3o');
  assert.equal(await page.locator('#start-declination_deg').getAttribute('aria-invalid'), 'true');
  assert.ok(await page.locator('#start-submit').isDisabled());
  assert.match(await page.locator('#start-submit').getAttribute('title'), /declination.*not a number/);
  assert.match(await page.locator('#start-why').innerText(), /not a number/);
  await page.fill('#start-declination_deg', '30');
  assert.ok(await page.locator('#start-submit').isEnabled());

  // A range is the console's to judge: 200° goes out, and comes back refused.
  await page.fill('#start-hour_angle_start_deg', '200');
  assert.ok(await page.locator('#start-submit').isEnabled());
  const expected = await rest(server.base, 'POST', '/observations', {
    declination_deg: 30,
    hour_angle_start_deg: 200,
    hour_angle_end_deg: 8,
    feed_speed_mm_s: 5,
  });
  assert.equal(expected.status, 422);
  await page.click('#start-submit');
  await page.locator('#start-refusal .reason').waitFor({ timeout: 10_000 });
  assert.equal(await page.locator('#start-refusal .reason').innerText(), expected.body.error);
  assert.match(await page.locator('#start-refusal .status').innerText(), /422/);
  await screenshot(page, 'live-refused');
  assert.equal((await rest(server.base, 'GET', '/status')).body.mode, 'idle');
  // Editing the form clears the old refusal.
  await page.fill('#start-hour_angle_start_deg', '-8');
  assert.equal(await page.locator('#start-refusal').innerText(), '');
  await context.close();
  // The browser logs the refused request itself; nothing else may fail.
  assert.deepEqual(
    errors.filter((e) => !/status of 422/.test(e)),
    [],
  );
});

test('a source mode from the form: only its fields shown, an unknown name refused with near matches, an otf map started by coordinates', async () => {
  const { page, context, errors } = await openPage(browser, server.base);
  await page.locator('#live-mode[data-mode="idle"]').waitFor({ timeout: 10_000 });
  await page.selectOption('#start-mode', 'otf');
  for (const id of ['declination_deg', 'hour_angle_start_deg', 'feed_speed_mm_s', 'duration_s', 'on_s']) {
    assert.ok(await page.locator(`#start-${id}`).isHidden(), `${id} hidden in otf`);
  }
  for (const id of ['source', 'ra_deg', 'dec_deg', 'start_utc', 'scan_axis', 'rows', 'row_length_arcmin', 'scan_speed_arcmin_s']) {
    assert.ok(await page.locator(`#start-${id}`).isVisible(), `${id} shown in otf`);
  }
  // A count must be whole.
  await page.fill('#start-source', '3C 286');
  await page.fill('#start-rows', '2.5');
  assert.ok(await page.locator('#start-submit').isDisabled());
  assert.match(await page.locator('#start-why').innerText(), /rows: not a whole number/);
  await page.fill('#start-rows', '2');
  // By name, the coordinates are not asked for; an unknown name is the console's to refuse.
  assert.ok(await page.locator('#start-ra_deg').isDisabled());
  await page.fill('#start-source', '3C 287');
  // The visibility line asks the console too, and shows its answer.
  await page.locator('#start-visibility', { hasText: 'nearest: 3C 286' }).waitFor({ timeout: 10_000 });
  await page.click('#start-submit');
  await page.locator('#start-refusal .reason').waitFor({ timeout: 10_000 });
  assert.match(await page.locator('#start-refusal .reason').innerText(), /3C 287.*3C 286/s);
  assert.match(await page.locator('#start-refusal .status').innerText(), /422/);

  // Two rows of 3′ along declination 2′ apart at 1′/s, by coordinates: where the
  // machine is parked (the paper's track start, δ 30°, H −8°), so the approach is short.
  await page.fill('#start-source', '');
  await page.fill('#start-ra_deg', ((raAtZenithNowDeg() + 8) % 360).toFixed(4));
  await page.fill('#start-dec_deg', '30');
  // Inside the workspace now and so today: the line gives the console's windows.
  const today = new Date().toISOString().slice(0, 10);
  await page.locator('#start-visibility[data-kind="inside"]').waitFor({ timeout: 10_000 });
  const line = await page.locator('#start-visibility').innerText();
  const ra = Number(await page.locator('#start-ra_deg').inputValue());
  const windows = (await rest(server.base, 'GET', `/visibility?ra_deg=${ra}&dec_deg=30&date=${today}`)).body.intervals;
  assert.match(line, new RegExp(`^in the workspace on ${today} \\(UTC\\): \\d\\d:\\d\\d–\\d\\d:\\d\\d`));
  assert.equal(line.split('–').length - 1, windows.length, `${line} against ${JSON.stringify(windows)}`);
  await page.selectOption('#start-scan_axis', 'dec');
  await page.fill('#start-row_length_arcmin', '3');
  await page.fill('#start-row_spacing_arcmin', '2');
  await page.fill('#start-scan_speed_arcmin_s', '1');
  await page.fill('#start-turnaround_s', '3');
  await page.fill('#start-label', 'otf from the form');
  await screenshot(page, 'live-otf-form');
  await page.click('#start-submit');
  await page.locator('#live-mode[data-mode="tracking"]').waitFor({ timeout: 15_000 });
  const runId = (await rest(server.base, 'GET', '/status')).body.run_id;
  await page.locator('#live-run', { hasText: `run ${runId} · otf from the form` }).waitFor({ timeout: 10_000 });
  const record = (await rest(server.base, 'GET', `/runs/${runId}`)).body;
  assert.equal(record.parameters.mode, 'otf');
  assert.deepEqual(record.parameters.source.otf, {
    scan_axis: 'dec',
    row_length_arcmin: 3,
    rows: 2,
    row_spacing_arcmin: 2,
    scan_speed_arcmin_s: 1,
    turnaround_s: 3,
  });
  assert.equal(record.parameters.source.duration_s, 15);
  assert.equal(record.parameters.source.dec_deg, 30);
  // Progress goes by the clock for a source (a map's hour angle runs back and forth):
  // before the track's UTC start, through the approach and the settling, the page
  // counts down to it.
  const startMs = Date.parse(record.parameters.source.start_utc);
  await page.locator('#live-eta', { hasText: 'starts in' }).waitFor({ timeout: 10_000 });
  const [eta, atMs] = await page.evaluate(() => [document.querySelector('#live-eta').textContent, Date.now()]);
  const [, min, sec] = eta.match(/starts in (?:(\d+) min )?(\d+) s/);
  const countdownS = Number(min ?? 0) * 60 + Number(sec);
  assert.ok(Math.abs(countdownS - (startMs - atMs) / 1000) < 2, `${eta} with the start ${(startMs - atMs) / 1000} s away`);
  assert.equal(await page.locator('#live-progress').innerText(), '0.0 %');
  // The map runs to its end; the sky path then shows its two rows: 2′ apart across
  // (right ascension, the cross-scan), each at least its 3′ along declination.
  await page.locator('#live-mode[data-mode="idle"]').waitFor({ timeout: countdownS * 1000 + 40_000 });
  assert.equal((await rest(server.base, 'GET', `/runs/${runId}`)).body.outcome, 'completed');
  const sky = page.locator('#sky-path');
  assert.ok(Number(await sky.getAttribute('data-points')) > 100, await sky.getAttribute('data-points'));
  const spanX = Number(await sky.getAttribute('data-span-x'));
  const spanY = Number(await sky.getAttribute('data-span-y'));
  assert.ok(Math.abs(spanX - 2) < 0.05, `across the rows ${spanX}′`);
  assert.ok(spanY >= 3 && spanY < 6, `along the rows ${spanY}′`);
  await sky.scrollIntoViewIfNeeded();
  await screenshot(page, 'live-sky-path');
  await context.close();
  // The browser logs the refused requests themselves (the unknown name's 404 and 422).
  assert.deepEqual(
    errors.filter((e) => !/status of (404|422)/.test(e)),
    [],
  );
});

test('E-stop raises a fault alarm; fault reset is offered only then; acknowledged and cleared, it leaves the list', async () => {
  const { page, context, errors } = await openPage(browser, server.base);
  await page.locator('#live-mode[data-mode="idle"]').waitFor({ timeout: 10_000 });
  assert.ok(await page.locator('#fault-reset').isDisabled());
  await page.click('#estop');
  await page.locator('#live-mode[data-mode="estopped"]').waitFor({ timeout: 10_000 });
  const alarm = page.locator('#alarm-list li[data-severity="fault"]');
  await alarm.waitFor({ timeout: 10_000 });
  assert.match(await alarm.innerText(), /E-stop/);
  assert.equal(await alarm.getAttribute('data-active'), 'true');
  assert.match(await alarm.locator('.ack').getAttribute('title'), /every console/);
  assert.equal(await page.locator('#alarm-count').getAttribute('data-level'), 'fault');
  assert.ok(await page.locator('#start-submit').isDisabled());
  assert.match(await page.locator('#start-submit').getAttribute('title'), /reset it first/);
  assert.ok(await page.locator('#stop').isDisabled());
  await page.locator('#fault-reset:not([disabled])').waitFor({ timeout: 5_000 });
  await screenshot(page, 'live-estopped');

  await page.click('#fault-reset');
  await page.locator('#live-mode[data-mode="idle"]').waitFor({ timeout: 10_000 });
  await page.locator('#alarm-list li[data-severity="fault"][data-active="false"]').waitFor({ timeout: 5_000 });
  assert.ok(await page.locator('#fault-reset').isDisabled());
  await alarm.locator('.ack').click();
  await page.locator('#alarm-list li[data-severity="fault"]').waitFor({ state: 'detached', timeout: 5_000 });
  // Alarms of the earlier run (a limited leg, say) stay until acknowledged; the E-stop is gone.
  assert.doesNotMatch(await page.locator('#alarm-list').innerText(), /E-stop/);
  await context.close();
  assert.deepEqual(errors, []);
});
