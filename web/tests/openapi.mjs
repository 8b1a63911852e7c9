// The OpenAPI snapshot the dashboard's types are generated from (web/openapi.json), and
// how to read the live document from a console: shared by `npm run api:update` and the
// test that the snapshot is the binary's.

import { join } from 'node:path';
import { webRoot } from './harness.mjs';

export const snapshotPath = join(webRoot, 'openapi.json');

/** `GET /api/v1/openapi.json` with a bearer token (the document is not public). */
export async function fetchOpenApi(base, token) {
  const r = await fetch(`${base}/api/v1/openapi.json`, { headers: { authorization: `Bearer ${token}` } });
  if (!r.ok) throw new Error(`GET /api/v1/openapi.json: ${r.status} ${await r.text()}`);
  return r.json();
}
