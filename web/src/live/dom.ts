// A few DOM helpers the live panels share.

import { applyGate } from '../session';

type Attrs = Record<string, string | number | boolean | undefined>;

/** An element with attributes (`class`, `title`, `data-*`, …) and children. */
export function h<K extends keyof HTMLElementTagNameMap>(
  tag: K,
  attrs: Attrs = {},
  ...children: (Node | string)[]
): HTMLElementTagNameMap[K] {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === false) continue;
    e.setAttribute(k, v === true ? '' : String(v));
  }
  e.append(...children);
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
