// Measures the dashboard against the real binary in Debian's headless Chromium: first
// contentful paint, time until the stream is live, and how the live page keeps up while
// an observation streams (animation frames per second, chart points, JS heap).
// Usage: node bench/paint.mjs [seconds of tracking, default 60]. Prints JSON.

import { launchBrowser, openPage, rest, startServer } from '../tests/harness.mjs';

const seconds = Number(process.argv[2] ?? 60);
const server = await startServer(['--stream-rate-hz', '30']);
const browser = await launchBrowser();
try {
  const loads = [];
  for (let i = 0; i < 5; i++) {
    const { page, context } = await openPage(browser, server.base);
    await page.locator('#conn[data-state="open"]').waitFor({ timeout: 10_000 });
    loads.push(
      await page.evaluate(() => {
        const nav = performance.getEntriesByType('navigation')[0];
        const fcp = performance.getEntriesByName('first-contentful-paint')[0];
        return { fcp_ms: fcp?.startTime ?? null, dom_ms: nav.domContentLoadedEventEnd, live_ms: performance.now() };
      }),
    );
    await context.close();
  }
  const { page } = await openPage(browser, server.base);
  await page.locator('#conn[data-state="open"]').waitFor({ timeout: 10_000 });
  const started = await rest(server.base, 'POST', '/observations', {
    declination_deg: 30,
    hour_angle_start_deg: -8,
    hour_angle_end_deg: 8,
    feed_speed_mm_s: 5,
    label: 'paint bench',
  });
  if (started.status !== 201) throw new Error(JSON.stringify(started.body));
  await page.waitForTimeout(seconds * 1000);
  const live = await page.evaluate(async () => {
    const frames = await new Promise((resolve) => {
      let n = 0;
      const t0 = performance.now();
      const step = () => (performance.now() - t0 < 5000 ? (n++, requestAnimationFrame(step)) : resolve(n / 5));
      requestAnimationFrame(step);
    });
    const points = [...document.querySelectorAll('[id^="plot-"]')].map((p) => Number(p.dataset.points));
    return { frames_per_s: frames, chart_points: Math.max(...points), js_heap_mb: performance.memory?.usedJSHeapSize / 2 ** 20 };
  });
  await rest(server.base, 'POST', '/observations/stop');
  const median = (k) => loads.map((l) => l[k]).sort((a, b) => a - b)[2];
  console.log(JSON.stringify({ loads, fcp_ms_median: median('fcp_ms'), live_ms_median: median('live_ms'), tracking_s: seconds, ...live }, null, 1));
} finally {
  await browser.close();
  await server.stop();
}
