// The one way the dashboard builds its DOM: elements made with `h`, text set as text
// (never parsed as HTML, so a label or a console's message cannot inject markup), and
// a few helpers the panels share.

import { applyGate } from './session';

type Attrs = Record<string, string | number | boolean | undefined>;
/** A child: a node, text, or nothing (null, undefined, false are left out). */
export type Child = Node | string | null | undefined | false;

/** An element with attributes (`class`, `title`, `style`, `data-*`, …) and children. */
export function h<K extends keyof HTMLElementTagNameMap>(tag: K, attrs: Attrs = {}, ...children: Child[]): HTMLElementTagNameMap[K] {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === false) continue;
    e.setAttribute(k, v === true ? '' : String(v));
  }
  for (const c of children) if (c !== null && c !== undefined && c !== false) e.append(c);
  return e;
}

/** Sets an element's text only when it changed (no layout work for equal text). */
export function setText(e: HTMLElement, text: string): void {
  if (e.textContent !== text) e.textContent = text;
}

/** A number with fixed decimals, or a dash when unknown. */
export function fmt(v: number | null | undefined, digits: number): string {
  return v === null || v === undefined || !Number.isFinite(v) ? '—' : v.toFixed(digits);
}

/** Enables or disables a control and says why it is disabled (the signed-in role and
 * the command lease may disable it too: `session.ts`). */
export function gate(b: HTMLButtonElement, enabled: boolean, why: string, whenEnabled: string): void {
  applyGate(b, enabled, why, whenEnabled);
}

/** Local wall-clock time of day, hh:mm:ss. */
export function clock(ms: number): string {
  return new Date(ms).toLocaleTimeString([], { hour12: false });
}
