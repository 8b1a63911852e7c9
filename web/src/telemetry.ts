// Reading a telemetry sample's numbers, in a module of its own so that the pure modules
// (the scene's geometry) need not load the API client and its session.

import type { Telemetry } from './api';

/** The number of column `name` of `t`; NaN when unknown or not a number (`utc`). */
export function telemetryNumber(t: Telemetry, name: string): number {
  const v = t[name];
  return typeof v === 'number' ? v : NaN;
}
