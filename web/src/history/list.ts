// #/history: the stored runs, newest first, a page at a time, with their key metrics;
// tick runs and "compare" overlays them.

import { api, ApiError, type RunsPage } from '../api';
import type { Context, Page } from '../context';
import { h } from '../dom';
import { duration, fixed, startTime, stat, trackText } from './format';
import { outcomePill } from './outcome';

const PAGE = 20;

export function createHistoryPage(el: HTMLElement, ctx: Context): Page {
  const button = (act: string, text: string, title?: string) => h('button', { type: 'button', 'data-act': act, title }, text);
  const compare = h('button', { type: 'button', 'data-act': 'compare', class: 'primary', disabled: true, title: 'Tick two or more runs' }, 'Compare');
  const chosenText = h('span', { class: 'muted', 'data-role': 'chosen' });
  const range = h('span', { class: 'mono', 'data-role': 'range' });
  const prev = button('prev', '← newer', 'Newer runs');
  const next = button('next', 'older →', 'Older runs');
  const refresh = button('refresh', 'Refresh');
  const body = h('tbody');
  const empty = h('p', { class: 'muted', 'data-role': 'empty', hidden: true }, 'No runs stored yet: start an observation on the live page.');
  const column = (text: string, num = false, title?: string) => h('th', { class: num ? 'num' : undefined, title }, text);
  el.replaceChildren(
    h(
      'div',
      { class: 'history' },
      h('div', { class: 'history-bar' }, h('h2', {}, 'Runs'), compare, chosenText, h('span', { class: 'spacer' }), prev, range, next, refresh),
      h(
        'div',
        { class: 'panel' },
        h(
          'table',
          { class: 'runs' },
          h(
            'thead',
            {},
            h(
              'tr',
              {},
              column(''),
              column('run', true),
              column('label'),
              column('outcome'),
              column('started'),
              column('duration', true),
              column('track'),
              column('predictor · supervisor'),
              column('feed RMS [mm]', true, 'true feed position error, RMS'),
              column('feed max [mm]', true, 'true feed position error, maximum'),
              column('pointing RMS [°]', true, 'true feed pointing error, RMS'),
            ),
          ),
          body,
        ),
        empty,
      ),
    ),
  );
  const chosen = new Set<number>();
  let offset = 0;
  let visible = false;
  let loading = 0;

  const updateChosen = () => {
    compare.disabled = chosen.size < 2;
    chosenText.textContent = chosen.size ? `${chosen.size} chosen: ${[...chosen].sort((a, b) => a - b).join(', ')}` : '';
  };
  const load = async () => {
    const mine = ++loading;
    let page: RunsPage;
    try {
      page = await api.get('/runs', { query: { offset, limit: PAGE } });
    } catch (e) {
      ctx.notify(`Runs could not be read: ${(e as ApiError).reason ?? e}`, 'error');
      return;
    }
    if (mine !== loading) return;
    if (page.runs.length === 0 && offset > 0) {
      offset = Math.max(0, offset - PAGE);
      return load();
    }
    body.replaceChildren(
      ...page.runs.map((r) => {
        const feed = stat(r.metrics, 'feed_true_pos_err_mm');
        const point = stat(r.metrics, 'feed_true_point_err_deg');
        const p = r.parameters ?? {};
        return h(
          'tr',
          { 'data-run': r.id, 'data-outcome': r.outcome },
          h('td', {}, h('input', { type: 'checkbox', 'aria-label': `choose run ${r.id}`, checked: chosen.has(r.id) })),
          h('td', { class: 'num' }, h('a', { href: `#/runs/${r.id}` }, String(r.id))),
          h('td', { class: 'label' }, h('a', { href: `#/runs/${r.id}` }, r.label || '(no label)')),
          h('td', {}, outcomePill(r.outcome)),
          h('td', { class: 'mono' }, startTime(r.started_at_ms)),
          h('td', { class: 'num' }, r.outcome === 'running' ? 'running' : duration(r, ctx.profile)),
          h('td', {}, trackText(r)),
          h('td', {}, `${p.predictor ?? '—'} · ${p.supervisor === undefined ? '—' : p.supervisor ? 'on' : 'off'}`),
          h('td', { class: 'num' }, fixed(feed?.rms, 3)),
          h('td', { class: 'num' }, fixed(feed?.max, 3)),
          h('td', { class: 'num' }, fixed(point?.rms, 4)),
        );
      }),
    );
    empty.hidden = page.total > 0;
    range.textContent = page.total ? `${offset + 1}–${offset + page.runs.length} of ${page.total}` : '0 runs';
    prev.disabled = offset === 0;
    next.disabled = offset + page.runs.length >= page.total;
    el.dataset.total = String(page.total);
  };

  body.addEventListener('change', (e) => {
    const box = e.target as HTMLInputElement;
    const id = Number(box.closest('tr')?.dataset.run);
    if (box.checked) chosen.add(id);
    else chosen.delete(id);
    updateChosen();
  });
  compare.addEventListener('click', () => {
    location.hash = `#/compare/${[...chosen].sort((a, b) => a - b).join(',')}`;
  });
  prev.addEventListener('click', () => {
    offset = Math.max(0, offset - PAGE);
    void load();
  });
  next.addEventListener('click', () => {
    offset += PAGE;
    void load();
  });
  refresh.addEventListener('click', () => void load());
  // A run that starts or ends changes the list.
  ctx.stream.onMessage((m) => {
    if (visible && m.type === 'event' && (m.event.kind === 'run_started' || m.event.kind === 'run_ended')) {
      // The recorder closes the run a moment after the loop reports its end.
      window.setTimeout(() => void load(), 500);
    }
  });
  return {
    show() {
      visible = true;
      updateChosen();
      void load();
    },
    hide() {
      visible = false;
    },
  };
}
