// The tuning panel against the real binary: a gain changed on the page reaches the
// console, shows in the panel and is undone; refused values change nothing; and the
// panel follows whatever shape GET /gains has, knowing the API from the build alone.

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

const gamma = '#gains-form [data-path="gamma_per_s"]';
const gains = async () => (await rest(server.base, 'GET', '/gains')).body;

async function openTuning() {
  const opened = await openPage(browser, server.base);
  await opened.page.locator(gamma).waitFor({ timeout: 10_000 });
  await opened.page.locator('#tuning').scrollIntoViewIfNeeded();
  return opened;
}

test('a gain changed in the panel is applied, shown, and undone', async () => {
  const { page, context, errors } = await openTuning();
  const before = await gains();
  assert.equal(Number(await page.locator(gamma).inputValue()), before.gamma_per_s);
  assert.ok(await page.locator('#gains-apply').isDisabled(), 'nothing to apply yet');
  assert.ok(await page.locator('#gains-undo').isDisabled());
  // Every key GET returns is an input, except the read-only adapted gains.
  for (const path of ['enabled', 'initial.0.kp', 'initial.5.ki_per_s', 'min.kd_s', 'max.kp', 'executive.0.kp', 'differentiator.rate_delta_m_s3']) {
    assert.equal(await page.locator(`#gains-form [data-path="${path}"]`).count(), 1, path);
  }
  assert.equal(await page.locator('#gains-form [data-path^="current"]').count(), 0);

  const next = before.gamma_per_s + 0.25;
  await page.fill(gamma, String(next));
  await page.click('#gains-apply');
  await page.locator('#gains-undo:not([disabled])').waitFor({ timeout: 10_000 });
  assert.equal((await gains()).gamma_per_s, next, 'the console holds the new γ');
  assert.equal(Number(await page.locator(gamma).inputValue()), next, 'the panel shows it');
  assert.equal(await page.locator('#gains-undo').innerText(), 'Undo (1)');
  assert.equal(await page.locator('#gains-refusal').innerText(), '');
  await screenshot(page, 'tuning-applied');

  await page.click('#gains-undo');
  // Disabled while the PUT is under way too: done once the undo stack is empty again.
  await page.waitForFunction(
    () => {
      const undo = document.querySelector('#gains-undo');
      return undo instanceof HTMLButtonElement && undo.disabled && undo.textContent === 'Undo';
    },
    null,
    { timeout: 10_000 },
  );
  const after = await gains();
  assert.equal(after.gamma_per_s, before.gamma_per_s, 'undo puts the old γ back');
  assert.deepEqual(after, before);
  assert.equal(Number(await page.locator(gamma).inputValue()), before.gamma_per_s);
  await context.close();
  assert.deepEqual(errors, []);
});

test('refused gains: the console\u2019s reason for a negative γ is shown, NaN never leaves the page, nothing changes', async () => {
  const { page, context, errors } = await openTuning();
  const before = await gains();
  const { current: _, ...body } = before;
  const expected = await rest(server.base, 'PUT', '/gains', { ...body, gamma_per_s: -1 });
  assert.equal(expected.status, 422);

  await page.fill(gamma, '-1');
  assert.ok(await page.locator('#gains-apply').isEnabled(), 'a sign is for the console to judge');
  await page.click('#gains-apply');
  await page.locator('#gains-refusal .reason').waitFor({ timeout: 10_000 });
  assert.equal(await page.locator('#gains-refusal .reason').innerText(), expected.body.error);
  assert.match(await page.locator('#gains-refusal .status').innerText(), /422/);
  assert.deepEqual(await gains(), before);
  assert.ok(await page.locator('#gains-undo').isDisabled(), 'a refused change is not on the undo stack');
  await screenshot(page, 'tuning-refused');

  // JSON cannot carry NaN: the page marks it and will not send it.
  await page.fill(gamma, 'NaN');
  assert.equal(await page.locator(gamma).getAttribute('aria-invalid'), 'true');
  assert.ok(await page.locator('#gains-apply').isDisabled());
  assert.match(await page.locator('#gains-apply').getAttribute('title'), /gamma_per_s: not a number/);
  assert.deepEqual(await gains(), before);
  await context.close();
  assert.deepEqual(
    errors.filter((e) => !/status of 422/.test(e)),
    [],
  );
});

test('the panel is built from the JSON GET /gains returns, whatever its shape', async () => {
  // A richer document than today's: per-leg initial and executive gains, the TD's δ.
  const legs = (kp) => Array.from({ length: 6 }, (_, i) => ({ kp: kp + i, ki_per_s: 100, kd_s: 0.25 }));
  const doc = {
    enabled: true,
    gamma_per_s: 0.5,
    td_delta_m_s2: 25,
    initial: legs(0.3),
    executive: legs(60),
    min: { kp: 0, ki_per_s: 0, kd_s: 0 },
    max: { kp: 1, ki_per_s: 30, kd_s: 0 },
    feedforward: [true, false],
    current: legs(0.4),
  };
  let sent = null;
  const context = await browser.newContext({ viewport: { width: 1440, height: 900 } });
  const page = await context.newPage();
  await page.route('**/api/v1/gains', async (route) => {
    if (route.request().method() === 'PUT') {
      sent = JSON.parse(route.request().postData());
      await route.fulfill({ json: { ...sent, current: null } });
    } else {
      await route.fulfill({ json: doc });
    }
  });
  // The panel knows the API from the build's OpenAPI snapshot: it never asks for the
  // document, and keys beyond the snapshot's are edited and sent back like the others.
  const asked = [];
  page.on('request', (r) => r.url().includes('openapi') && asked.push(r.url()));
  await page.goto(server.base + '/');
  await page.locator('#gains-form [data-path="executive.5.kp"]').waitFor({ timeout: 10_000 });
  await page.locator('#tuning').scrollIntoViewIfNeeded();
  assert.equal(await page.locator('#gains-form [data-path="executive.5.kp"]').inputValue(), '65');
  assert.equal(await page.locator('#gains-form [data-path="initial.0.ki_per_s"]').inputValue(), '100');
  assert.equal(await page.locator('#gains-form [data-path^="current"]').count(), 0, 'read-only keys are not inputs');
  // Labels from the keys, units from their suffixes.
  const form = await page.locator('#gains-form').innerText();
  assert.match(form, /td δ/);
  assert.match(form, /m\/s²/);
  assert.match(form, /executive/);
  assert.match(form, /ki 1\/s/);
  assert.ok(await page.locator('#gains-save').isVisible(), 'a save endpoint gets its button');
  await screenshot(page, 'tuning-extended');

  await page.fill('#gains-form [data-path="executive.2.kd_s"]', '0.5');
  await page.fill('#gains-form [data-path="td_delta_m_s2"]', '30');
  await page.click('#gains-form [data-path="feedforward.1"]');
  await page.click('#gains-apply');
  await page.locator('#gains-undo:not([disabled])').waitFor({ timeout: 10_000 });
  const { current: _, ...expected } = structuredClone(doc);
  expected.executive[2].kd_s = 0.5;
  expected.td_delta_m_s2 = 30;
  expected.feedforward = [true, true];
  assert.deepEqual(sent, expected, 'the same shape and types go back, without the read-only keys');
  assert.deepEqual(asked, [], 'no request for the OpenAPI document');
  await context.close();
});
