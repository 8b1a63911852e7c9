// #/scene: the 3D view alone, filling the window (a wall display's view), fed by the
// stream. The scene is built when the page shows and freed when it hides.

import type { Context, Page } from '../context';
import { telemetryNumber } from '../telemetry';
import { fmt, h } from '../dom';
import { createScene, type SceneView } from './index';

export function createScenePage(el: HTMLElement, ctx: Context): Page {
  const readout = h('span', { class: 'mono scene-readout', 'data-role': 'readout' }, 'no sample yet');
  const host = h('div', { class: 'scene-host', 'data-role': 'host' });
  el.replaceChildren(
    h(
      'div',
      { class: 'scene-page' },
      h(
        'div',
        { class: 'scene-head' },
        h('h2', {}, 'Machine'),
        h(
          'span',
          { class: 'muted' },
          "towers, cables, cabin, Stewart legs and feed as the stream reports them, on the console's geometry (GET /machine) — drag to turn, wheel to zoom",
        ),
        readout,
      ),
      host,
    ),
  );
  let view: SceneView | null = null;
  ctx.stream.onMessage((msg) => {
    if (!view || msg.type !== 'status' || !msg.telemetry) return;
    view.update(msg.telemetry);
    const t = msg.telemetry;
    const f = (name: string, d: number) => fmt(telemetryNumber(t, name), d);
    readout.textContent =
      `cabin z ${f('cabin_meas_z_m', 3)} m · feed error ${f('feed_meas_pos_err_mm', 3)} mm · ` + `pointing ${f('feed_meas_point_err_deg', 4)}°`;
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
