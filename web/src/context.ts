// What every page shares: the stream, the loaded profile and the machine resolved from
// it, and a way to report.

import type { Health, MachineDoc, Profile } from './api';
import type { Stream } from './stream';

export interface Context {
  stream: Stream;
  profile: Profile;
  /** `GET /machine`: the control core's geometry (the 3D view's). */
  machine: MachineDoc;
  health: Health;
  /** Shows a message in the page's toast; errors stay until dismissed. */
  notify: (message: string, kind?: 'info' | 'error') => void;
}

/** A page of the dashboard, shown by the router with the route's parameters. */
export interface Page {
  show(params: string[]): void;
  hide?(): void;
}
