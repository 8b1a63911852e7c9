// The 3D view of the machine: placeholder until it lands.

import type { Profile, Telemetry } from '../api';

export interface SceneView {
  /** Moves the model to a telemetry sample. */
  update(t: Telemetry): void;
  /** Frees the GPU resources. */
  dispose(): void;
}

export function createScene(container: HTMLElement, _profile: Profile): SceneView {
  container.textContent = '3D view';
  return { update() {}, dispose() {} };
}
