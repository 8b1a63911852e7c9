// `npm run api:update`: the OpenAPI document of a freshly started `feedtrack serve` (the
// binary FEEDTRACK_BIN names, else target/debug/feedtrack) written to web/openapi.json,
// the snapshot the dashboard's API types are generated from. The document needs a
// token like every other read under /api/v1, so a viewer's is made on the temporary
// database.

import { writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { fetchOpenApi, snapshotPath } from '../tests/openapi.mjs';
import { startServer, tokenAdd } from '../tests/harness.mjs';

const server = await startServer([], { takeLease: false });
try {
  const doc = await fetchOpenApi(server.base, tokenAdd(server, 'viewer', 'api-update'));
  writeFileSync(snapshotPath, `${JSON.stringify(doc, null, 2)}\n`);
  console.log(`${join('web', 'openapi.json')}: ${Object.keys(doc.paths).length} paths, ${Object.keys(doc.components?.schemas ?? {}).length} schemas`);
} finally {
  await server.stop();
}
