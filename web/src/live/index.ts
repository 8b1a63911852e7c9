// The live view: where the machine is, what it is doing, how well, and the controls.
// Stream messages fill the panels' state as they arrive; the DOM and the charts are
// brought up to date at most once per animation frame.

import type { Status, Telemetry } from '../api';
import type { Context, Page } from '../context';
import { createScene, type SceneView } from '../scene';
import { Alarms } from './alarms';
import { Commands } from './commands';
import { h } from '../dom';
import { Health } from './health';
import { ObserveForm } from './observe';
import { Plots } from './plots';
import { Progress } from './progress';
import { SchedulePanel } from './schedule';
import { SkyPath } from './skypath';
import { Tuning } from './tuning';

export function createLivePage(el: HTMLElement, ctx: Context): Page {
  const progress = new Progress();
  const commands = new Commands(ctx.notify);
  const health = new Health();
  const alarms = new Alarms(ctx.notify);
  const plots = new Plots();
  const schedulePanel = new SchedulePanel(ctx.notify);
  const skyPath = new SkyPath();
  const form = new ObserveForm(
    (id, track) => track && progress.remember(id, track),
    () => void schedulePanel.refresh(),
    ctx.notify,
    ctx.profile.control.predictor,
  );
  const tuning = new Tuning(ctx.notify);
  const sceneBox = h('div', { class: 'scene-box' });
  const scenePanel = h('div', { class: 'panel scene', id: 'scene' }, sceneBox);

  el.classList.add('live');
  el.replaceChildren(
    h('div', { class: 'live-top' }, progress.el, commands.el, health.el),
    h('div', { class: 'live-main' }, plots.el, h('div', { class: 'live-side' }, scenePanel, skyPath.el, alarms.el, form.el, schedulePanel.el)),
    tuning.el,
  );
  const scene: SceneView = createScene(sceneBox, ctx.profile, ctx.machine);

  let status: Status | null = null;
  let telemetry: Telemetry | null = null;
  let lastTick = -1;
  let connected = ctx.stream.state === 'open';
  let visible = false;
  let frame = 0;
  let nextPlotMs = 0;
  let pending = false;

  const draw = () => {
    frame = 0;
    if (!visible) return;
    const now = Date.now();
    if (status) {
      progress.update(status, now);
      health.update(status);
    }
    commands.update(status, connected);
    form.update(status, connected);
    tuning.updateCurrent(telemetry, now);
    alarms.render();
    skyPath.draw();
    // The charts take at most a third of the time: with long windows on a slow machine
    // they redraw less often rather than fall behind the stream.
    if (now >= nextPlotMs) {
      const t0 = performance.now();
      plots.draw();
      nextPlotMs = now + 2 * (performance.now() - t0);
    } else {
      pending = true;
    }
    if (pending && frame === 0) {
      pending = false;
      frame = requestAnimationFrame(draw);
    }
  };
  const schedule = () => {
    if (frame === 0 && visible) frame = requestAnimationFrame(draw);
  };

  ctx.stream.onState((c) => {
    connected = c === 'open';
    schedule();
  });
  ctx.stream.onMessage((m) => {
    schedulePanel.onMessage(m);
    const now = Date.now();
    if (m.type === 'status') {
      // Every snapshot carries the server's whole alarm list.
      alarms.update(m.alarms);
      status = m.status;
      telemetry = m.telemetry;
      // A snapshot of a loop that has not ticked since the last one adds no point.
      if (telemetry && status.loop_health.ticks !== lastTick) {
        lastTick = status.loop_health.ticks;
        plots.push(now / 1000, telemetry, status);
        skyPath.push(telemetry, status);
        // A hidden view costs no frames; it catches up with the newest sample on show.
        if (visible) scene.update(telemetry);
      }
    }
    schedule();
  });

  return {
    show() {
      visible = true;
      if (telemetry) scene.update(telemetry);
      schedule();
    },
    hide() {
      visible = false;
    },
  };
}
