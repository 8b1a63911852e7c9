// What every page shares: the stream, the loaded profile and the machine resolved from
// it, and a way to report.

import type { Health, MachineDoc, Profile } from './api';
import type { Notify } from './outcome';
import type { Stream } from './stream';

export interface Context {
  stream: Stream;
  profile: Profile;
  /** `GET /machine`: the control core's geometry (the 3D view's). */
  machine: MachineDoc;
  health: Health;
  /** Shows a message in the page's toast; errors, and commands whose outcome is still
   * pending, stay until dismissed or replaced. */
  notify: Notify;
}

/** A page of the dashboard, shown by the router with the route's parameters. */
export interface Page {
  show(params: string[]): void;
  hide?(): void;
}
