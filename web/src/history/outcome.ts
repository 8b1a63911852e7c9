// A run's outcome as a coloured pill (the colour from `data-outcome`, style.css).

import { h } from '../dom';

export function outcomePill(outcome: string): HTMLElement {
  return h('span', { class: 'outcome', 'data-outcome': outcome }, outcome);
}
