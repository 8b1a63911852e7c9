// Starts the real feedtrack binary on a free loopback port with a temporary database and
// the simulated profile, and Debian's Chromium through playwright-core against it.

import { spawn, spawnSync } from 'node:child_process';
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

// The admin token each server printed in its sign-in URL, by base URL: `rest` signs with
// it and every browser context starts signed in as the page that opened that URL would.
const tokens = new Map();

function signedInState() {
  return {
    cookies: [],
    origins: [...tokens].map(([origin, token]) => ({ origin, localStorage: [{ name: 'feedtrack.token', value: token }] })),
  };
}

/** Starts `feedtrack serve`; resolves once it prints its address and sign-in URL, having
 * traded that URL's one-time code for the admin token as the dashboard does (unless
 * `signIn` is false: then `adopt` takes the token a page signed in with) and taken the
 * command lease with it (unless `takeLease` is false). */
export async function startServer(extraArgs = [], { takeLease = true, signIn = true } = {}) {
  const dir = mkdtempSync(join(tmpdir(), 'feedtrack-web-'));
  const args = [
    'serve',
    '--listen',
    '127.0.0.1:0',
    '--db',
    join(dir, 'runs.db'),
    '--sim-park',
    'paper-start',
    '--web-dir',
    join(webRoot, 'dist'),
    ...extraArgs,
  ];
  const child = spawn(binary(), args, { stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  child.stderr.on('data', (d) => (log += d));
  const { base, signInUrl, code } = await new Promise((resolveBase, reject) => {
    const timer = setTimeout(() => reject(new Error(`no address within 60 s:\n${log}`)), 60_000);
    let out = '';
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/serving (http:\/\/[0-9.:]+)\/.*\n(.*)\n/);
      if (m) {
        clearTimeout(timer);
        const url = m[2].match(/(http:\/\/\S+#sign-in=(ftc_[0-9a-f]+))/);
        resolveBase({ base: m[1], signInUrl: url ? url[1] : null, code: url ? url[2] : null });
      }
    });
    child.on('exit', (code) => reject(new Error(`feedtrack exited with ${code}:\n${log}`)));
  });
  const adopt = async (token) => {
    tokens.set(base, token);
    server.token = token;
    if (takeLease) {
      const r = await rest(base, 'POST', '/lease');
      if (r.status !== 200) throw new Error(`the lease was refused: ${JSON.stringify(r.body)}`);
    }
  };
  const server = {
    base,
    signInUrl,
    token: null,
    adopt,
    db: join(dir, 'runs.db'),
    log: () => log,
    async stop() {
      child.kill('SIGTERM');
      await new Promise((r) => (child.exitCode !== null ? r() : child.on('exit', r)));
      tokens.delete(base);
      rmSync(dir, { recursive: true, force: true });
    },
  };
  if (code && signIn) {
    const r = await rest(base, 'POST', '/session/first-admin', { code });
    if (r.status !== 201) throw new Error(`the sign-in code was refused: ${JSON.stringify(r.body)}`);
    await adopt(r.body.token);
  }
  return server;
}

/** `feedtrack token add` on a server's database: the new token. */
export function tokenAdd(server, role, name) {
  const r = spawnSync(binary(), ['token', 'add', '--role', role, '--name', name, '--db', server.db], { encoding: 'utf8' });
  if (r.status !== 0) throw new Error(`token add: ${r.stderr}`);
  return r.stdout.trim();
}

/** Debian's Chromium, headless, with the flags this machine needs (WebGL by SwiftShader). */
export async function launchBrowser() {
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    headless: true,
    args: [
      '--no-sandbox',
      '--disable-gpu',
      '--enable-unsafe-swiftshader',
      '--disable-quic',
      '--no-first-run',
      '--disable-background-networking',
      '--disable-component-update',
      '--disable-sync',
    ],
  });
  // A context a test makes itself starts signed in too; pass `storageState: undefined`
  // for one that is not.
  const newContext = browser.newContext.bind(browser);
  browser.newContext = (options = {}) => newContext({ storageState: signedInState(), ...options });
  return browser;
}

/** A page on a fresh context at laptop size, signed in through the server's printed
 * sign-in URL (`token`: another token's instead); console errors are collected. */
export async function openPage(browser, base, viewport = { width: 1440, height: 900 }, token = tokens.get(base)) {
  const context = await browser.newContext({ viewport, acceptDownloads: true, storageState: undefined });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
  await page.goto(token ? `${base}/#token=${token}` : base + '/');
  return { page, context, errors };
}

export async function screenshot(page, name, options = {}) {
  mkdirSync(resultsDir, { recursive: true });
  await page.screenshot({ path: join(resultsDir, `${name}.png`), ...options });
}

/** REST against the same server, for set-up and checks the page does not show. */
export async function rest(base, method, path, body, token = tokens.get(base)) {
  const headers = body === undefined ? {} : { 'content-type': 'application/json' };
  if (token) headers.authorization = `Bearer ${token}`;
  const r = await fetch(`${base}/api/v1${path}`, {
    method,
    headers,
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const text = await r.text();
  return { status: r.status, body: text ? JSON.parse(text) : null };
}

/** Polls `f` every 200 ms until it gives a truthy value, which it returns; fails naming
 * `what` after `timeoutMs`. */
export async function waitFor(what, f, timeoutMs = 30_000) {
  const t0 = Date.now();
  for (;;) {
    const v = await f();
    if (v) return v;
    if (Date.now() - t0 > timeoutMs) throw new Error(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 200));
  }
}

/** Holds `db` with an exclusive SQLite transaction in another process (python3), so a
 * write the console makes waits for it; resolves once held, to `release()`, which
 * commits and resolves once the lock is gone. */
export async function holdDatabase(db) {
  const script = [
    'import sqlite3, sys',
    'c = sqlite3.connect(sys.argv[1], isolation_level=None, timeout=30)',
    'c.execute("BEGIN EXCLUSIVE")',
    'print("locked", flush=True)',
    'sys.stdin.readline()',
    'c.execute("COMMIT")',
    'print("released", flush=True)',
  ].join('\n');
  const child = spawn('python3', ['-c', script, db], { stdio: ['pipe', 'pipe', 'inherit'] });
  let out = '';
  const said = (word) =>
    new Promise((resolveSaid, reject) => {
      const look = () => (out.includes(word) ? resolveSaid() : null);
      child.stdout.on('data', (d) => {
        out += d;
        look();
      });
      child.on('exit', (code) => (out.includes(word) ? resolveSaid() : reject(new Error(`the lock holder exited with ${code}: ${out}`))));
      look();
    });
  await said('locked');
  return {
    async release() {
      child.stdin.end('\n');
      await said('released');
    },
    kill: () => child.kill(),
  };
}

/** A right ascension at the zenith of the profile's site (25° N, 106.856° E) now, deg:
 * mean sidereal time, which leaves the source near the zenith (precession since J2000
 * moves it a third of a degree). */
export function raAtZenithNowDeg() {
  const days = Date.now() / 86_400_000 - 10_957.5;
  return (((280.460_618_37 + 360.985_647_366_29 * days + 106.856) % 360) + 360) % 360;
}
