// The 3D view in Chromium (WebGL through SwiftShader): it draws the machine (the canvas
// holds lit pixels), draws only when a sample comes or the camera moves, follows the
// cabin, and moves with the stream during an observation.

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

/**
 * The WebGL canvas's pixels, counted in the page: how many differ from the clear colour
 * and, when `keep` names an earlier snapshot, how many differ from it.
 */
async function pixels(page, keep, against) {
  return page.evaluate(([keep, against]) => {
    const gl = document.querySelector('#page-scene .scene3d canvas');
    const c = document.createElement('canvas');
    c.width = gl.width;
    c.height = gl.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(gl, 0, 0);
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    const near = (i, r, g, b) => Math.abs(d[i] - r) + Math.abs(d[i + 1] - g) + Math.abs(d[i + 2] - b) <= 30;
    let lit = 0;
    let changed = 0;
    const old = against ? window.__snapshots[against] : null;
    for (let i = 0; i < d.length; i += 4) {
      // The clear colour is #0b0e13.
      if (!near(i, 0x0b, 0x0e, 0x13)) lit++;
      if (old && !near(i, old[i], old[i + 1], old[i + 2])) changed++;
    }
    if (keep) (window.__snapshots ??= {})[keep] = d;
    return { lit, changed, total: d.length / 4 };
  }, [keep, against]);
}

const dataset = (page, key) => page.locator('#page-scene .scene3d').evaluate((el, k) => el.dataset[k] ?? null, key);

test('the 3D view draws the machine, idles without a render loop, and moves with the stream', async () => {
  const { page, errors } = await openPage(browser, server.base, { width: 1280, height: 800 });
  await page.goto(`${server.base}/#/scene`);
  const host = page.locator('#page-scene .scene3d');
  await host.waitFor();
  await page.waitForFunction(() => Number(document.querySelector('#page-scene .scene3d')?.dataset.samples ?? 0) >= 3, null, { timeout: 15_000 });

  const overview = await pixels(page);
  assert.ok(overview.total > 100_000, `a canvas of a real size: ${overview.total} px`);
  // Dish, towers, labels and cables: a visible share of the frame, not a blank canvas.
  assert.ok(overview.lit > overview.total * 0.01, `lit pixels: ${overview.lit} of ${overview.total}`);
  await screenshot(page, 'scene-overview');

  // Frames follow samples (30 a second while the stream runs), never a free-running loop.
  const f0 = Number(await dataset(page, 'frames'));
  const s0 = Number(await dataset(page, 'samples'));
  await page.waitForTimeout(1500);
  const f1 = Number(await dataset(page, 'frames'));
  const s1 = Number(await dataset(page, 'samples'));
  assert.ok(s1 - s0 >= 20, `the stream feeds the view: ${s1 - s0} samples in 1.5 s`);
  assert.ok(f1 - f0 <= s1 - s0 + 2, `${f1 - f0} frames for ${s1 - s0} samples`);

  await page.getByRole('button', { name: 'Follow cabin' }).click();
  await page.waitForFunction(() => document.querySelector('#page-scene .scene3d')?.dataset.follow === 'true');
  const r = await rest(server.base, 'POST', '/observations', {
    declination_deg: 30, hour_angle_start_deg: -8, hour_angle_end_deg: -7.8, feed_speed_mm_s: 5, label: 'scene',
  });
  assert.equal(r.status, 201, JSON.stringify(r.body));
  // The track's clock runs once the settling at its start is over.
  for (const t0 = Date.now(); ; await page.waitForTimeout(200)) {
    const s = (await rest(server.base, 'GET', '/status')).body;
    if (s.mode === 'tracking' && s.hour_angle_deg > -7.9995) break;
    assert.ok(Date.now() - t0 < 20_000, `the track never started: ${JSON.stringify(s)}`);
  }
  await page.waitForTimeout(500);
  const cabinA = (await dataset(page, 'cabin')).split(',').map(Number);
  const trailA = Number(await dataset(page, 'trail'));
  await pixels(page, 'a');
  await page.waitForTimeout(2500);
  const cabinB = (await dataset(page, 'cabin')).split(',').map(Number);
  const b = await pixels(page, null, 'a');
  const trailB = Number(await dataset(page, 'trail'));
  const moved = Math.hypot(...cabinA.map((v, i) => v - cabinB[i]));
  assert.ok(moved > 0.002, `the cabin moved ${moved * 1000} mm in 2.5 s of tracking`);
  // Zoomed on the cabin, the moving cabin, legs and cables change the picture.
  assert.ok(b.changed > 200, `pixels changed while tracking: ${b.changed}`);
  // The desired feed positions seen draw the track behind the feed.
  assert.ok(trailB > trailA && trailA > 0, `track points: ${trailA} → ${trailB}`);
  assert.ok(b.lit > b.total * 0.02, `the cabin fills the zoomed view: ${b.lit} lit`);
  await screenshot(page, 'scene-follow');

  await rest(server.base, 'POST', '/observations/stop');
  // Leaving the page frees the view (its canvas goes away).
  await page.goto(`${server.base}/#/history`);
  await page.waitForFunction(() => !document.querySelector('#page-scene .scene3d canvas'));
  assert.deepEqual(errors, []);
});
