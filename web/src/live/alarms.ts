// Alarms from the stream's events: what is active, since when, and whether someone here
// has acknowledged it. The console keeps no acknowledgements yet, so they live on this
// page only, and every acknowledge button says so.

import type { StreamEvent } from '../api';
import { clock, h, setText } from './dom';

/** The controller's alarm bits (`Alarms` in server/control/src/controller.rs). */
const ALARM_BITS: [number, string][] = [
  [1 << 0, 'a leg command was clamped to its stroke, velocity or acceleration limit'],
  [1 << 1, 'the desired platform pose left the task space and was clamped'],
  [1 << 2, 'the predictor failed; the latest measurement was used'],
  [1 << 3, 'a cabin sample was refused (out of order or non-finite)'],
  [1 << 4, 'the feed could not be reconstructed from the leg feedback'],
  [1 << 5, 'the macro feedback correction is at its limit'],
  [1 << 6, 'the sag-aware cable statics failed; straight lengths were commanded'],
];

const ACK_TITLE = 'Acknowledged on this page only: the console has no alarm acknowledgement yet';
const MAX_ENTRIES = 100;

type Severity = 'fault' | 'alarm' | 'notice';

interface Entry {
  key: string;
  severity: Severity;
  text: string;
  firstMs: number;
  lastMs: number;
  tick: number | undefined;
  count: number;
  active: boolean;
  acked: boolean;
}

export class Alarms {
  readonly el: HTMLElement;
  private readonly entries = new Map<string, Entry>();
  private readonly list = h('ul', { class: 'alarm-list', id: 'alarm-list' });
  private readonly count = h('span', { class: 'alarm-count', id: 'alarm-count' }, '0');
  private readonly ackAll = h('button', { type: 'button', title: ACK_TITLE }, 'ack all');
  private dirty = true;
  private seq = 0;

  constructor() {
    this.ackAll.addEventListener('click', () => {
      for (const e of this.entries.values()) e.acked = true;
      this.prune();
    });
    this.el = h(
      'div',
      { class: 'panel alarms' },
      h('div', { class: 'panel-head' }, h('h3', {}, 'Alarms ', this.count), this.ackAll),
      this.list,
    );
  }

  private raise(key: string, severity: Severity, text: string, nowMs: number, tick?: number): void {
    const e = this.entries.get(key);
    if (e) {
      Object.assign(e, { lastMs: nowMs, tick, count: e.count + 1, active: true, acked: false, text });
    } else {
      this.entries.set(key, { key, severity, text, firstMs: nowMs, lastMs: nowMs, tick, count: 1, active: true, acked: false });
      if (this.entries.size > MAX_ENTRIES) this.entries.delete(this.entries.keys().next().value as string);
    }
    this.dirty = true;
  }

  private clear(key: string): void {
    const e = this.entries.get(key);
    if (e) e.active = false;
    this.prune();
  }

  /** Cleared and acknowledged alarms leave the list. */
  private prune(): void {
    for (const [k, e] of this.entries) if (!e.active && e.acked) this.entries.delete(k);
    this.dirty = true;
  }

  onEvent(ev: StreamEvent, nowMs: number): void {
    const tick = ev.tick;
    const bits = typeof ev.bits === 'number' ? ev.bits : 0;
    switch (ev.kind) {
      case 'alarms_raised':
        for (const [bit, text] of ALARM_BITS) if (bits & bit) this.raise(`alarm:${bit}`, 'alarm', text, nowMs, tick);
        break;
      case 'alarms_cleared':
        for (const [bit] of ALARM_BITS) if (bits & bit) this.clear(`alarm:${bit}`);
        break;
      case 'faulted':
        this.raise('fault', 'fault', `fault: ${String(ev.reason ?? 'unknown')}`, nowMs, tick);
        break;
      case 'mode_changed':
        if (ev.to === 'estopped') this.raise('estop', 'fault', 'E-stop: the commands are frozen', nowMs, tick);
        if (ev.from === 'estopped') this.clear('estop');
        if (ev.from === 'fault') this.clear('fault');
        break;
      case 'command':
        if (ev.result !== 'accepted') this.raise(`command:${this.seq++}`, 'notice', `${String(ev.command)} refused: ${String(ev.result)}`, nowMs, tick);
        break;
    }
  }

  /** Rebuilds the list if anything changed (called once per frame at most). */
  render(): void {
    if (!this.dirty) return;
    this.dirty = false;
    const entries = [...this.entries.values()].sort((a, b) => b.lastMs - a.lastMs);
    const unacked = entries.filter((e) => !e.acked).length;
    setText(this.count, String(entries.length));
    this.count.dataset.level = unacked > 0 ? (entries.some((e) => !e.acked && e.severity === 'fault') ? 'fault' : 'alarm') : '';
    this.ackAll.disabled = unacked === 0;
    const rows = entries.map((e) => {
      const ack = h('button', { type: 'button', class: 'ack', title: ACK_TITLE, disabled: e.acked }, e.acked ? 'acked' : 'ack');
      ack.addEventListener('click', () => {
        e.acked = true;
        this.prune();
      });
      return h(
        'li',
        { 'data-severity': e.severity, 'data-active': String(e.active), 'data-acked': String(e.acked), title: e.tick === undefined ? '' : `tick ${e.tick}` },
        h('span', { class: 'sev' }, e.severity),
        h('span', { class: 'num time' }, clock(e.lastMs)),
        h('span', { class: 'text' }, e.text, e.count > 1 ? h('span', { class: 'muted' }, ` ×${e.count}`) : ''),
        h('span', { class: 'state' }, e.active ? 'active' : 'cleared'),
        ack,
      );
    });
    if (rows.length === 0) rows.push(h('li', { class: 'empty' }, 'no alarms'));
    this.list.replaceChildren(...rows);
  }
}
