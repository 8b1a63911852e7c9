// The OpenAPI snapshot the dashboard's types are generated from (web/openapi.json) is the
// document the binary serves: a field renamed in Rust shows here first, and rebuilding
// after `npm run api:update` shows every place of the page it breaks.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { startServer, tokenAdd } from './harness.mjs';
import { fetchOpenApi, snapshotPath } from './openapi.mjs';

let server;
before(async () => {
  server = await startServer([], { takeLease: false });
});
after(async () => {
  await server?.stop();
});

test('web/openapi.json is the binary\u2019s own OpenAPI document', async () => {
  const served = await fetchOpenApi(server.base, tokenAdd(server, 'viewer', 'openapi-snapshot'));
  const snapshot = JSON.parse(readFileSync(snapshotPath, 'utf8'));
  assert.deepEqual(
    snapshot,
    served,
    'web/openapi.json is stale: run `cd web && npm run api:update` (FEEDTRACK_BIN=… for a binary other than target/debug/feedtrack), then `npm run build` and fix what the new types break',
  );
});
