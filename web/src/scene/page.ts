// #/scene: the 3D view alone, filling the window (a wall display's view), fed by the
// stream. The scene is built when the page shows and freed when it hides.

import type { Context, Page } from '../context';
import { createScene, type SceneView } from './index';

export function createScenePage(el: HTMLElement, ctx: Context): Page {
  el.innerHTML = `
    <div class="scene-page">
      <div class="scene-head">
        <h2>Machine</h2>
        <span class="muted">towers, cables, cabin, Stewart legs and feed as the stream reports them, on the console's geometry (GET /machine) — drag to turn, wheel to zoom</span>
        <span class="mono scene-readout" data-role="readout">no sample yet</span>
      </div>
      <div class="scene-host" data-role="host"></div>
    </div>`;
  const host = el.querySelector<HTMLElement>('[data-role="host"]')!;
  const readout = el.querySelector<HTMLElement>('[data-role="readout"]')!;
  let view: SceneView | null = null;
  ctx.stream.onMessage((msg) => {
    if (!view || msg.type !== 'status' || !msg.telemetry) return;
    view.update(msg.telemetry);
    const t = msg.telemetry;
    const f = (v: number | null | undefined, d: number) => (v === null || v === undefined ? '—' : v.toFixed(d));
    readout.textContent =
      `cabin z ${f(t.cabin_meas_z_m, 3)} m · feed error ${f(t.feed_pos_err_mm, 3)} mm · ` +
      `pointing ${f(t.feed_point_err_deg, 4)}°`;
  });
  return {
    show() {
      view ??= createScene(host, ctx.profile, ctx.machine, { workspace: true });
    },
    hide() {
      view?.dispose();
      view = null;
    },
  };
}
