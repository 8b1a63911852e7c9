// The schedule panel against the real binary: an observation queued from the start form
// at a UTC start is begun by the console at its time and shown with its run; a queued
// entry is moved to another start and removed; an E-stop pauses the schedule, the console's refusal of a resume
// before the reset appears word for word, and after the reset it resumes.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { launchBrowser, openPage, raAtZenithNowDeg, rest, screenshot, startServer } from './harness.mjs';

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

/** The UTC instant `s` seconds from now, ISO 8601 to the second. */
const isoIn = (s) => new Date(Math.floor(Date.now() / 1000 + s) * 1000).toISOString().replace('.000Z', 'Z');

test('an observation queued from the form begins at its time; an E-stop pauses the schedule until a resume after the reset', async () => {
  const { page, context, errors } = await openPage(browser, server.base);
  await page.locator('#live-mode[data-mode="idle"]').waitFor({ timeout: 10_000 });
  await page.locator('#schedule-list li.empty').waitFor({ timeout: 10_000 });
  assert.match(await page.locator('#schedule-state').innerText(), /^running: 0 queued/);

  // Where the machine is parked (the paper's track start: δ 30°, H −8°), so the approach is short.
  await page.selectOption('#start-mode', 'track');
  await page.fill('#start-ra_deg', ((raAtZenithNowDeg() + 8) % 360).toFixed(4));
  await page.fill('#start-dec_deg', '30');
  await page.fill('#start-duration_s', '8');
  await page.fill('#start-label', 'scheduled from the form');
  // "now" is a start, not a time on the clock.
  assert.equal(await page.locator('#start-start_utc').inputValue(), 'now');
  assert.ok(await page.locator('#schedule-submit').isDisabled());
  assert.match(await page.locator('#schedule-submit').getAttribute('title'), /UTC instant, not now/);
  const start = isoIn(30);
  await page.fill('#start-start_utc', start);
  await page.click('#schedule-submit');
  const first = page.locator('#schedule-list li[data-state="queued"]', { hasText: 'scheduled from the form' });
  await first.waitFor({ timeout: 10_000 });
  assert.match(await first.innerText(), new RegExp(start.replace('T', ' ')));
  const firstId = Number(await first.getAttribute('data-id'));
  // A second, much later, for the pause and the removal.
  await page.fill('#start-label', 'later');
  await page.fill('#start-start_utc', isoIn(600));
  await page.click('#schedule-submit');
  const later = page.locator('#schedule-list li[data-state="queued"]', { hasText: 'later' });
  await later.waitFor({ timeout: 10_000 });
  assert.match(await page.locator('#schedule-state').innerText(), /^running: 2 queued/);
  // Moved to another start: a time the console cannot read is refused, word for word.
  await later.locator('.move').click();
  await later.locator('.move-start').fill('at nine');
  await later.locator('.move-save').click();
  await page.locator('#schedule-error', { hasText: 'ISO 8601' }).waitFor({ timeout: 10_000 });
  const moved = isoIn(900);
  await later.locator('.move-start').fill(moved);
  await later.locator('.move-save').click();
  await page.locator('#schedule-list li[data-state="queued"]', { hasText: moved.replace('T', ' ') }).waitFor({ timeout: 10_000 });
  assert.equal(await page.locator('.move-form').count(), 0, 'the form closes once moved');
  const entries = (await rest(server.base, 'GET', '/schedule')).body.entries;
  assert.equal(entries.find((e) => e.label === 'later').start_utc, moved);
  await screenshot(page, 'live-schedule');

  // The console begins it by itself; the line links its run.
  const started = page.locator(`#schedule-list li[data-id="${firstId}"][data-state="started"] a.run`);
  await started.waitFor({ timeout: 45_000 });
  const runId = Number((await started.innerText()).match(/run (\d+)/)[1]);
  const record = (await rest(server.base, 'GET', `/runs/${runId}`)).body;
  assert.equal(record.label, 'scheduled from the form');
  assert.equal(Date.parse(record.parameters.source.start_utc), Date.parse(start));
  await page.locator('#live-mode[data-mode="tracking"]').waitFor({ timeout: 10_000 });

  await page.click('#estop');
  await page.locator('#schedule-state[data-kind="paused"]', { hasText: 'paused: E-stop' }).waitFor({ timeout: 10_000 });
  assert.ok(await page.locator('#schedule-pause').isDisabled());
  await page.click('#schedule-resume');
  await page.locator('#schedule-error', { hasText: 'reset it before resuming' }).waitFor({ timeout: 10_000 });
  await page.locator('#fault-reset:not([disabled])').waitFor({ timeout: 5_000 });
  await page.click('#fault-reset');
  await page.locator('#live-mode[data-mode="idle"]').waitFor({ timeout: 15_000 });
  await page.click('#schedule-resume');
  await page.locator('#schedule-state[data-kind="running"]').waitFor({ timeout: 10_000 });
  // The E-stopped run's outcome is the run's own.
  const outcome = (await rest(server.base, 'GET', `/runs/${runId}`)).body.outcome;
  assert.notEqual(outcome, 'running');
  await page.locator(`#schedule-list li[data-id="${firstId}"]`, { hasText: `run ${runId}: ${outcome}` }).waitFor({ timeout: 35_000 });

  await later.locator('.remove').click();
  await later.waitFor({ state: 'detached', timeout: 10_000 });
  const schedule = (await rest(server.base, 'GET', '/schedule')).body;
  assert.deepEqual(
    schedule.entries.map((e) => [e.id, e.state]),
    [[firstId, 'started']],
  );
  await context.close();
  // The refused move and resume are logged by the browser itself.
  assert.deepEqual(
    errors.filter((e) => !/status of (409|422)/.test(e)),
    [],
  );
});
