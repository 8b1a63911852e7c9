// Reading the loaded profile (`GET /profile`), whose shape is the TOML file's: a table by
// name, or an empty one when the profile has none (so every value read has a default).

import type { Profile } from './api';

export function profileTable(profile: Profile, name: string): Record<string, unknown> {
  const t = profile[name];
  return t !== null && typeof t === 'object' && !Array.isArray(t) ? (t as Record<string, unknown>) : {};
}
