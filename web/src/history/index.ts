// History: placeholders until the run list, run page and compare land.

import type { Context, Page } from '../context';

export function createHistoryPage(el: HTMLElement, _ctx: Context): Page {
  el.innerHTML = '<h2>History</h2>';
  return { show() {} };
}

export function createRunPage(el: HTMLElement, _ctx: Context): Page {
  return { show: (p) => (el.innerHTML = `<h2>Run ${p[0] ?? ''}</h2>`) };
}

export function createComparePage(el: HTMLElement, _ctx: Context): Page {
  return { show: (p) => (el.innerHTML = `<h2>Compare ${p[0] ?? ''}</h2>`) };
}
