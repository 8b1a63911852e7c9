// The 3D view in Chromium (WebGL through SwiftShader): it draws the machine (the canvas
// holds lit pixels), draws only when a sample comes or the camera moves, follows the
// cabin, and moves with the stream during an observation; its geometry is GET /machine's,
// its legs' clearance is the drawn legs' own, and the Workspace overlay draws every
// point of GET /workspace.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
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
  return page.evaluate(
    ([keep, against]) => {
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
    },
    [keep, against],
  );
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
    declination_deg: 30,
    hour_angle_start_deg: -8,
    hour_angle_end_deg: -7.8,
    feed_speed_mm_s: 5,
    label: 'scene',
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

/** The scene's dataset once it has drawn a few samples, on a fresh page at #/scene. */
async function scenePage() {
  const opened = await openPage(browser, server.base, { width: 1280, height: 800 });
  await opened.page.goto(`${server.base}/#/scene`);
  await opened.page.waitForFunction(() => Number(document.querySelector('#page-scene .scene3d')?.dataset.samples ?? 0) >= 3, null, { timeout: 15_000 });
  return opened;
}

const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);

/** The smallest distance between two segments by brute force: many points along each. */
function sampledDistance([p1, q1], [p2, q2], n = 400) {
  const at = (p, q, s) => [p[0] + (q[0] - p[0]) * s, p[1] + (q[1] - p[1]) * s, p[2] + (q[2] - p[2]) * s];
  const a = Array.from({ length: n + 1 }, (_, i) => at(p1, q1, i / n));
  const b = Array.from({ length: n + 1 }, (_, i) => at(p2, q2, i / n));
  let best = Infinity;
  for (const x of a) for (const y of b) best = Math.min(best, dist(x, y));
  return best;
}

test('the 3D view draws the machine GET /machine describes, and shows how close its legs come', async () => {
  const machine = (await rest(server.base, 'GET', '/machine')).body;
  const { page, errors } = await scenePage();
  // One sample's view: the dataset and the legend read together.
  const drawn = await page.locator('#page-scene .scene3d').evaluate((el) => ({
    ...el.dataset,
    legend: el.querySelector('.scene-gap').textContent,
    warned: el.querySelector('.scene-gap').classList.contains('warn'),
  }));
  const legs = machine.stewart.base_joints_m.length;
  assert.equal(Number(drawn.legs), legs);
  assert.equal(legs, 6);

  // The model's joints, attachments and anchors are the document's, in its order.
  const joints = JSON.parse(drawn.joints);
  const same = (drawn, api, what) => {
    assert.equal(drawn.length, api.length, what);
    drawn.forEach((p, i) => assert.ok(dist(p, api[i]) < 1e-5, `${what} ${i + 1}: ${p} drawn, ${api[i]} in /machine`));
  };
  same(joints.base, machine.stewart.base_joints_m, 'universal joint');
  same(joints.platform, machine.stewart.platform_joints_m, 'spherical joint');
  same(joints.attachments, machine.cables.attachments_m, 'cable attachment');
  same(joints.anchors, machine.cables.anchors_m, 'cable anchor');

  // The legs as drawn (global frame, wherever the cabin is): the universal ends are the
  // base joints moved as one body and the spherical ends the platform joints, so every
  // distance between two ends is the document's, leg by leg; each leg is in its stroke.
  const ends = JSON.parse(drawn.legEnds).map((e) => [e.slice(0, 3), e.slice(3, 6)]);
  assert.equal(ends.length, legs);
  for (let i = 0; i < legs; i++) {
    for (let j = i + 1; j < legs; j++) {
      const base = dist(machine.stewart.base_joints_m[i], machine.stewart.base_joints_m[j]);
      const plat = dist(machine.stewart.platform_joints_m[i], machine.stewart.platform_joints_m[j]);
      assert.ok(
        Math.abs(dist(ends[i][0], ends[j][0]) - base) < 1e-5,
        `universal joints ${i + 1}–${j + 1}: ${dist(ends[i][0], ends[j][0])} m, /machine ${base} m`,
      );
      assert.ok(
        Math.abs(dist(ends[i][1], ends[j][1]) - plat) < 1e-5,
        `spherical joints ${i + 1}–${j + 1}: ${dist(ends[i][1], ends[j][1])} m, /machine ${plat} m`,
      );
    }
    const length = dist(ends[i][0], ends[i][1]);
    assert.ok(length >= machine.stewart.min_leg_length_m && length <= machine.stewart.max_leg_length_m, `leg ${i + 1} is ${length} m long`);
  }

  // The clearance: the smallest gap between two legs' bodies, of the legs drawn, against
  // a brute-force look at every pair of the same segments.
  const limit = 2 * machine.stewart.min_clearance_mm;
  assert.equal(Number(drawn.gapLimitMm), limit);
  const gap = Number(drawn.gapMm);
  const pair = drawn.gapPair.split(',').map(Number);
  let sampled = Infinity;
  for (let i = 0; i < legs; i++)
    for (let j = i + 1; j < legs; j++) sampled = Math.min(sampled, sampledDistance(ends[i], ends[j]) * 1000 - machine.stewart.leg_diameter_mm);
  assert.ok(Math.abs(gap - sampled) < 0.2, `smallest gap ${gap} mm on the page, ${sampled} mm sampled`);
  const pairGap = sampledDistance(ends[pair[0] - 1], ends[pair[1] - 1]) * 1000 - machine.stewart.leg_diameter_mm;
  assert.ok(pair[0] >= 1 && pair[1] <= legs && pair[0] < pair[1] && Math.abs(pairGap - gap) < 0.2, `legs ${pair}: ${pairGap} mm sampled`);
  // On the default machine, parked, the legs are 14.8 mm apart: over the 10 mm warning.
  assert.ok(gap > limit, `gap ${gap} mm, warning under ${limit} mm`);
  assert.ok(Math.abs(gap - machine.stewart.home_gap_mm) < 1, `gap ${gap} mm, ${machine.stewart.home_gap_mm} mm at home`);
  assert.equal(drawn.legend, `closest legs ${pair[0]}–${pair[1]}: ${gap.toFixed(1)} mm`);
  assert.equal(drawn.warned, false);
  assert.deepEqual(errors, []);
  await page.context().close();
});

test('the Workspace overlay is fetched when first switched on and draws every point of GET /workspace', async () => {
  const map = (await rest(server.base, 'GET', '/workspace')).body;
  assert.ok(map.points.length > 1000, `${map.points.length} points in /workspace`);
  const { page, errors } = await scenePage();
  const asked = [];
  page.on('request', (r) => new URL(r.url()).pathname === '/api/v1/workspace' && asked.push(r.url()));
  const host = page.locator('#page-scene .scene3d');
  const button = page.getByRole('button', { name: 'Workspace' });
  assert.equal(await dataset(page, 'workspace'), 'off');
  assert.equal(await button.getAttribute('aria-pressed'), 'false');
  assert.equal(await host.locator('.scene-ws-legend').isVisible(), false);
  await page.waitForTimeout(500);
  assert.deepEqual(asked, [], 'the map is not asked for before the overlay is switched on');

  // Looking down on the focal surface from above, closer than the whole field.
  const box = await host.locator('canvas').boundingBox();
  const [cx, cy] = [box.x + box.width / 2, box.y + box.height / 2];
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  await page.mouse.move(cx, cy + 300, { steps: 10 });
  await page.mouse.up();
  for (let i = 0; i < 5; i++) await page.mouse.wheel(0, -200);
  await page.waitForTimeout(500);
  const without = await pixels(page, 'without');

  await button.click();
  await page.waitForFunction(() => document.querySelector('#page-scene .scene3d')?.dataset.workspace === 'on', null, { timeout: 20_000 });
  assert.equal(asked.length, 1);
  assert.equal(Number(await dataset(page, 'workspacePoints')), map.points.length);
  await page.waitForTimeout(300);
  const withMap = await pixels(page, null, 'without');
  // The points cover a good part of the view; the machine itself stands still.
  assert.ok(withMap.changed > 10_000, `pixels the overlay changed: ${withMap.changed} (lit before: ${without.lit})`);
  const legend = await host.locator('.scene-ws-legend').textContent();
  assert.ok(legend.includes(`${map.points.length} directions`) && legend.includes(`feasible ${map.feasible_points}`), legend);
  for (const limit of new Set(map.points.filter((p) => !p.feasible).map((p) => p.limiting))) assert.ok(legend.includes(limit), `${limit} in ${legend}`);
  await screenshot(page, 'scene-workspace');

  // Off and on again: hidden, then shown without asking the console a second time.
  await button.click();
  await page.waitForFunction(() => document.querySelector('#page-scene .scene3d')?.dataset.workspace === 'off');
  await page.waitForTimeout(300);
  const off = await pixels(page, null, 'without');
  assert.ok(off.changed < withMap.changed / 10, `pixels changed with the overlay off again: ${off.changed}`);
  assert.equal(await host.locator('.scene-ws-legend').isVisible(), false);
  await button.click();
  await page.waitForFunction(() => document.querySelector('#page-scene .scene3d')?.dataset.workspace === 'on');
  assert.equal(asked.length, 1);
  assert.deepEqual(errors, []);
  await page.context().close();
});

/** A profile as TOML from `GET /profile`'s tables (every number written as a float). */
function toml(doc) {
  const value = (v) =>
    typeof v === 'number' ? (Number.isInteger(v) ? v.toFixed(1) : String(v)) : Array.isArray(v) ? `[${v.map(value).join(', ')}]` : JSON.stringify(v);
  const out = [];
  const table = (obj, path) => {
    const plain = Object.entries(obj).filter(([, v]) => v === null || typeof v !== 'object' || Array.isArray(v));
    if (path.length && plain.length) out.push(`[${path.join('.')}]`);
    for (const [k, v] of plain) out.push(`${k} = ${value(v)}`);
    for (const [k, v] of Object.entries(obj)) if (v && typeof v === 'object' && !Array.isArray(v)) table(v, [...path, k]);
  };
  table(doc, []);
  return `${out.join('\n')}\n`;
}

test('legs closer than twice the minimum clearance are drawn in the warning colour', async () => {
  // The default machine with legs 6 mm thicker: 8.8 mm apart, buildable (over 5 mm) but
  // under the 10 mm warning.
  const profile = (await rest(server.base, 'GET', '/profile')).body;
  profile.stewart.leg_diameter_mm += 6;
  const dir = mkdtempSync(join(tmpdir(), 'feedtrack-scene-'));
  const file = join(dir, 'thick-legs.toml');
  writeFileSync(file, toml(profile));
  const thick = await startServer(['--profile', file]);
  try {
    const machine = (await rest(thick.base, 'GET', '/machine')).body;
    assert.equal(machine.stewart.leg_diameter_mm, profile.stewart.leg_diameter_mm);
    const limit = 2 * machine.stewart.min_clearance_mm;
    assert.ok(machine.stewart.home_gap_mm < limit && machine.stewart.task_space.buildable, JSON.stringify(machine.stewart));
    const { page, errors } = await openPage(browser, thick.base, { width: 1280, height: 800 });
    await page.goto(`${thick.base}/#/scene`);
    await page.waitForFunction(() => Number(document.querySelector('#page-scene .scene3d')?.dataset.samples ?? 0) >= 3, null, { timeout: 15_000 });
    await page.getByRole('button', { name: 'Follow cabin' }).click();
    await page.waitForTimeout(500);
    const drawn = await page.locator('#page-scene .scene3d').evaluate((el) => ({
      ...el.dataset,
      legend: el.querySelector('.scene-gap').textContent,
      warned: el.querySelector('.scene-gap').classList.contains('warn'),
    }));
    const gap = Number(drawn.gapMm);
    assert.ok(gap < limit && Math.abs(gap - machine.stewart.home_gap_mm) < 1, `gap ${gap} mm, warning under ${limit} mm`);
    assert.ok(drawn.warned, `the legend warns: ${drawn.legend}`);
    const warnedLegs = drawn.warnedLegs.split(',').map(Number);
    for (const leg of drawn.gapPair.split(',').map(Number)) assert.ok(warnedLegs.includes(leg), `leg ${leg} of the closest pair in ${warnedLegs}`);
    // The canvas holds the warning colour (#ff5a4f): nothing else in the view is that red.
    const red = await page.evaluate(() => {
      const gl = document.querySelector('#page-scene .scene3d canvas');
      const c = document.createElement('canvas');
      [c.width, c.height] = [gl.width, gl.height];
      const ctx = c.getContext('2d');
      ctx.drawImage(gl, 0, 0);
      const d = ctx.getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - 0xff) + Math.abs(d[i + 1] - 0x5a) + Math.abs(d[i + 2] - 0x4f) < 60) n++;
      return n;
    });
    assert.ok(red > 100, `pixels in the warning colour: ${red}`);
    await screenshot(page, 'scene-legs-warning');
    assert.deepEqual(errors, []);
    await page.context().close();
  } finally {
    await thick.stop();
    rmSync(dir, { recursive: true, force: true });
  }
});
