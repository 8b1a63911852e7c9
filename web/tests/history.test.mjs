// History in Chromium against two short runs made over REST: the list shows both with
// labels and outcomes, a run's page plots its stored telemetry and lists its events, its
// CSV download has the docs/TELEMETRY.md header and one row per stored tick, the Parquet
// download is a Parquet file, and compare overlays both runs with their metrics side by
// side.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { launchBrowser, openPage, rest, screenshot, startServer, waitFor } from './harness.mjs';

// The telemetry columns as docs/TELEMETRY.md lists them.
const POSES = ['feed_des', 'feed_meas', 'feed_true', 'cabin_des', 'cabin_meas', 'cabin_pred', 'cabin_true'];
const LEGS = [1, 2, 3, 4, 5, 6];
const COLUMNS = [
  't_s',
  'utc',
  'hour_angle_deg',
  'ra_app_deg',
  'dec_app_deg',
  ...POSES.flatMap((p) => ['x_m', 'y_m', 'z_m', 'qw', 'qx', 'qy', 'qz'].map((s) => `${p}_${s}`)),
  ...LEGS.map((i) => `leg${i}_cmd_m`),
  ...LEGS.map((i) => `leg${i}_act_m`),
  ...LEGS.map((i) => `cable${i}_cmd_m`),
  ...['kp', 'ki', 'kd'].flatMap((k) => LEGS.map((i) => `${k}${i}`)),
  'feed_meas_pos_err_mm',
  'feed_meas_point_err_deg',
  'cabin_meas_pos_err_mm',
  'cabin_meas_point_err_deg',
  'loop_late_us',
];

let server;
let browser;
let runs; // [{id, label, outcome, ticks}]

async function run(label, supervisor, stopAfterMs) {
  const r = await rest(server.base, 'POST', '/observations', {
    declination_deg: 30,
    hour_angle_start_deg: -8,
    hour_angle_end_deg: -7.8,
    feed_speed_mm_s: 5,
    supervisor,
    label,
  });
  assert.equal(r.status, 201, JSON.stringify(r.body));
  const id = r.body.run_id;
  if (stopAfterMs) {
    await new Promise((res) => setTimeout(res, stopAfterMs));
    assert.equal((await rest(server.base, 'POST', '/observations/stop')).status, 200);
  }
  const detail = await waitFor(`run ${id} to close`, async () => {
    const d = (await rest(server.base, 'GET', `/runs/${id}`)).body;
    return d.outcome !== 'running' && (await rest(server.base, 'GET', '/status')).body.mode === 'idle' ? d : null;
  });
  return { id, label, outcome: detail.outcome, ticks: detail.ticks };
}

before(async () => {
  server = await startServer();
  browser = await launchBrowser();
  // One whole short track with the supervisor, one stopped 3 s into its track without it
  // (its first 5 s settle, which the summary leaves out).
  runs = [await run('supervised', true, 0), await run('unsupervised', false, 8000)];
});
after(async () => {
  await browser?.close();
  await server?.stop();
});

test('the runs list shows both runs with labels, outcomes and metrics', async () => {
  assert.equal(runs[0].outcome, 'completed');
  assert.equal(runs[1].outcome, 'stopped');
  const { page, errors } = await openPage(browser, server.base);
  await page.goto(`${server.base}/#/history`);
  const rows = page.locator('table.runs tbody tr');
  await waitFor('two rows', async () => (await rows.count()) === 2);
  // Newest first.
  for (const [i, r] of [runs[1], runs[0]].entries()) {
    const row = rows.nth(i);
    assert.equal(await row.getAttribute('data-run'), String(r.id));
    assert.equal(await row.locator('td.label').innerText(), r.label);
    assert.equal(await row.locator('.outcome').innerText(), r.outcome);
    // Feed RMS position error in mm: a number, not a dash.
    assert.match(await row.locator('td').nth(8).innerText(), /^\d+\.\d{3}$/);
  }
  assert.ok(await page.locator('[data-act="compare"]').isDisabled(), 'compare needs two runs');
  await screenshot(page, 'history-list');
  assert.deepEqual(errors, []);
});

test('a run page plots its stored telemetry, lists its events and downloads its CSV and Parquet', async () => {
  const r = runs[0];
  const { page, errors } = await openPage(browser, server.base);
  await page.goto(`${server.base}/#/history`);
  await page.locator(`tr[data-run="${r.id}"] td.label a`).click();
  await page.waitForURL(`**/#/runs/${r.id}`);
  const plots = page.locator('.run-page .plot-panel');
  await waitFor('three plots', async () => (await plots.count()) === 3);
  for (let i = 0; i < 3; i++) {
    const points = Number(await plots.nth(i).getAttribute('data-points'));
    assert.ok(points >= 1000 && points <= 2000, `plot ${i}: ${points} points`);
  }
  assert.match(await plots.nth(0).getAttribute('data-series'), /feed max\|feed min\|cabin max\|cabin min/);
  assert.match(await plots.nth(2).getAttribute('data-series'), /leg 6 cmd\|leg 6 act/);
  // The plot has drawn something: its canvas is not blank.
  const lit = await plots
    .nth(0)
    .locator('canvas')
    .evaluate((c) => {
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 3; i < d.length; i += 4) if (d[i] > 0) n++;
      return n;
    });
  assert.ok(lit > 2000, `plot pixels drawn: ${lit}`);
  const events = await page.locator('table.events tbody').innerText();
  assert.match(events, /run started/);
  assert.match(events, /run completed/);
  assert.match(await page.locator('table.metrics').innerText(), /feed position error \(true\)/);
  // The gains stored with the run, six legs alike in the shipped profile: said once.
  const params = await page.locator('table.params').innerText();
  assert.match(params, /AIPID γ, initial gains\s+γ [\d.]+ \/s · kp [\d.]+ · ki [\d.]+ \/s · kd [\d.]+ s/);
  assert.doesNotMatch(params, /undefined|leg 1:/);
  await screenshot(page, 'history-run');

  const link = page.locator('[data-role="csv"]');
  assert.ok(await link.getAttribute('download'));
  const [download] = await Promise.all([page.waitForEvent('download'), link.click()]);
  // Followed through a one-use ticket: no token in a URL the history keeps.
  assert.match(download.url(), new RegExp(`/api/v1/runs/${r.id}/telemetry\\.csv\\?ticket=ftd_[0-9a-f]{64}$`));
  assert.ok(!download.url().includes(server.token), download.url());
  assert.equal(download.suggestedFilename(), `run-${r.id}-telemetry.csv`);
  assert.equal((await fetch(download.url())).status, 401, 'the link works once');
  const text = readFileSync(await download.path(), 'utf8');
  const lines = text.trimEnd().split('\n');
  assert.deepEqual(lines[0].split(','), COLUMNS);
  assert.equal(lines.length - 1, r.ticks, 'one row per stored tick');
  assert.equal(lines[1].split(',').length, COLUMNS.length);
  // Each tick's instant on the console's clock, ISO 8601 to the microsecond, within
  // the run's stored start and end.
  const utc = lines.slice(1).map((l) => l.split(',')[1]);
  assert.ok(
    utc.every((u) => /^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{6}Z$/.test(u)),
    utc.find((u) => !/Z$/.test(u)),
  );
  const record = (await rest(server.base, 'GET', `/runs/${r.id}`)).body;
  const [first, last] = [Date.parse(utc[0]), Date.parse(utc[utc.length - 1])];
  assert.ok(first >= record.started_at_ms - 1000 && last <= record.ended_at_ms + 1000, `${utc[0]} … ${utc[utc.length - 1]}`);
  assert.ok(last - first > 0.9 * (r.ticks - 1), `${r.ticks} ticks from ${utc[0]} to ${utc[utc.length - 1]}`);

  const parquet = page.locator('[data-role="parquet"]');
  assert.equal(await parquet.getAttribute('download'), `run-${r.id}-telemetry.parquet`);
  const [file] = await Promise.all([page.waitForEvent('download'), parquet.click()]);
  const bytes = readFileSync(await file.path());
  assert.equal(bytes.subarray(0, 4).toString('latin1'), 'PAR1', 'the Parquet magic number first');
  assert.equal(bytes.subarray(-4).toString('latin1'), 'PAR1', 'and last');
  assert.deepEqual(errors, []);
});

test('compare overlays both runs and sets their metrics side by side', async () => {
  const { page, errors } = await openPage(browser, server.base);
  await page.goto(`${server.base}/#/history`);
  await waitFor('rows', async () => (await page.locator('table.runs tbody tr').count()) === 2);
  for (const r of runs) await page.locator(`tr[data-run="${r.id}"] input[type="checkbox"]`).check();
  await page.locator('[data-act="compare"]').click();
  const ids = runs.map((r) => r.id).sort((a, b) => a - b);
  await page.waitForURL(`**/#/compare/${ids.join(',')}`);
  const plots = page.locator('.compare-page .plot-panel');
  await waitFor('three plots', async () => (await plots.count()) === 3);
  for (let i = 0; i < 3; i++) {
    const series = await plots.nth(i).getAttribute('data-series');
    for (const r of runs) assert.ok(series.includes(`run ${r.id} ${r.label} max`), `plot ${i}: ${series}`);
  }
  const table = page.locator('table.compare-table');
  const head = await table.locator('thead').innerText();
  for (const r of runs) assert.match(head, new RegExp(`run ${r.id} ${r.label}`));
  assert.match(head, new RegExp(`Δ vs run ${ids[0]}`));
  const cells = await table.locator('tr[data-metric="feed_true_pos_err_mm.rms"] td').allInnerTexts();
  // metric name, first run, second run, difference against the first
  assert.equal(cells.length, 4, cells.join(' | '));
  assert.match(cells[1], /^\d+\.\d{4}$/);
  assert.match(cells[2], /^\d+\.\d{4}$/);
  const d = Number(cells[2]) - Number(cells[1]);
  // The table subtracts unrounded values: the shown difference is within a rounding step.
  assert.ok(Math.abs(parseFloat(cells[3]) - d) <= 1.5e-4, `${cells[3]} for ${d}`);
  assert.match(cells[3], /^[+-]\d+\.\d{4} \([+-]\d+\.\d %\)$/);
  await screenshot(page, 'history-compare', { fullPage: true });
  assert.deepEqual(errors, []);
});
