// The live view: placeholder until its panels land.

import type { Context, Page } from '../context';

export function createLivePage(el: HTMLElement, _ctx: Context): Page {
  el.innerHTML = '<h2>Live</h2>';
  return { show() {} };
}
