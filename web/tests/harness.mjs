// Starts the real feedtrack binary on a free loopback port with a temporary database and
// the simulated profile, and Debian's Chromium through playwright-core against it.

import { spawn } from 'node:child_process';
import { mkdtempSync, mkdirSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = dirname(fileURLToPath(import.meta.url));
export const webRoot = resolve(here, '..');
const repoRoot = resolve(webRoot, '..');
export const resultsDir = join(webRoot, 'test-results');

function binary() {
  const target = process.env.CARGO_TARGET_DIR ?? join(repoRoot, 'target');
  return process.env.FEEDTRACK_BIN ?? join(target, 'debug', 'feedtrack');
}

/** Starts `feedtrack serve`; resolves with its base URL once it prints its address. */
export async function startServer(extraArgs = []) {
  const dir = mkdtempSync(join(tmpdir(), 'feedtrack-web-'));
  const args = [
    'serve', '--listen', '127.0.0.1:0', '--db', join(dir, 'runs.db'),
    '--sim-park', 'paper-start', '--web-dir', join(webRoot, 'dist'), ...extraArgs,
  ];
  const child = spawn(binary(), args, { stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  child.stderr.on('data', (d) => (log += d));
  const base = await new Promise((resolveBase, reject) => {
    const timer = setTimeout(() => reject(new Error(`no address within 60 s:\n${log}`)), 60_000);
    let out = '';
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/serving (http:\/\/[0-9.:]+)\//);
      if (m) {
        clearTimeout(timer);
        resolveBase(m[1]);
      }
    });
    child.on('exit', (code) => reject(new Error(`feedtrack exited with ${code}:\n${log}`)));
  });
  return {
    base,
    log: () => log,
    async stop() {
      child.kill('SIGTERM');
      await new Promise((r) => (child.exitCode !== null ? r() : child.on('exit', r)));
      rmSync(dir, { recursive: true, force: true });
    },
  };
}

/** Debian's Chromium, headless, with the flags this machine needs (WebGL by SwiftShader). */
export async function launchBrowser() {
  return chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    headless: true,
    args: [
      '--no-sandbox', '--disable-gpu', '--enable-unsafe-swiftshader', '--disable-quic',
      '--no-first-run', '--disable-background-networking', '--disable-component-update',
      '--disable-sync',
    ],
  });
}

/** A page on a fresh context at laptop size; console errors are collected. */
export async function openPage(browser, base, viewport = { width: 1440, height: 900 }) {
  const context = await browser.newContext({ viewport, acceptDownloads: true });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
  await page.goto(base + '/');
  return { page, context, errors };
}

export async function screenshot(page, name, options = {}) {
  mkdirSync(resultsDir, { recursive: true });
  await page.screenshot({ path: join(resultsDir, `${name}.png`), ...options });
}

/** REST against the same server, for set-up and checks the page does not show. */
export async function rest(base, method, path, body) {
  const r = await fetch(`${base}/api/v1${path}`, {
    method,
    headers: body === undefined ? {} : { 'content-type': 'application/json' },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const text = await r.text();
  return { status: r.status, body: text ? JSON.parse(text) : null };
}
