// #/history: the stored runs, newest first, a page at a time, with their key metrics;
// tick runs and "compare" overlays them.

import { api, ApiError } from '../api';
import type { Context, Page } from '../context';
import { duration, esc, fixed, outcomePill, startTime, stat, trackText } from './format';
import type { RunsPage } from './types';

const PAGE = 20;

export function createHistoryPage(el: HTMLElement, ctx: Context): Page {
  el.innerHTML = `
    <div class="history">
      <div class="history-bar">
        <h2>Runs</h2>
        <button type="button" data-act="compare" class="primary" disabled title="Tick two or more runs">Compare</button>
        <span class="muted" data-role="chosen"></span>
        <span class="spacer"></span>
        <button type="button" data-act="prev" title="Newer runs">← newer</button>
        <span class="mono" data-role="range"></span>
        <button type="button" data-act="next" title="Older runs">older →</button>
        <button type="button" data-act="refresh">Refresh</button>
      </div>
      <div class="panel">
        <table class="runs">
          <thead><tr>
            <th></th><th class="num">run</th><th>label</th><th>outcome</th><th>started</th><th class="num">duration</th>
            <th>track</th><th>predictor · supervisor</th>
            <th class="num" title="true feed position error, RMS">feed RMS [mm]</th>
            <th class="num" title="true feed position error, maximum">feed max [mm]</th>
            <th class="num" title="true feed pointing error, RMS">pointing RMS [°]</th>
          </tr></thead>
          <tbody></tbody>
        </table>
        <p class="muted" data-role="empty" hidden>No runs stored yet: start an observation on the live page.</p>
      </div>
    </div>`;
  const q = <T extends HTMLElement>(s: string) => el.querySelector<T>(s)!;
  const body = q<HTMLTableSectionElement>('tbody');
  const compare = q<HTMLButtonElement>('[data-act="compare"]');
  const chosenText = q<HTMLElement>('[data-role="chosen"]');
  const range = q<HTMLElement>('[data-role="range"]');
  const prev = q<HTMLButtonElement>('[data-act="prev"]');
  const next = q<HTMLButtonElement>('[data-act="next"]');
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
    body.innerHTML = page.runs
      .map((r) => {
        const feed = stat(r.metrics, 'feed_pos_err_mm');
        const point = stat(r.metrics, 'feed_point_err_deg');
        const p = r.parameters ?? {};
        return `<tr data-run="${r.id}" data-outcome="${esc(r.outcome)}">
          <td><input type="checkbox" aria-label="choose run ${r.id}" ${chosen.has(r.id) ? 'checked' : ''}></td>
          <td class="num"><a href="#/runs/${r.id}">${r.id}</a></td>
          <td class="label"><a href="#/runs/${r.id}">${esc(r.label || '(no label)')}</a></td>
          <td>${outcomePill(r.outcome)}</td>
          <td class="mono">${startTime(r.started_at_ms)}</td>
          <td class="num">${r.outcome === 'running' ? 'running' : duration(r, ctx.profile)}</td>
          <td>${esc(trackText(r))}</td>
          <td>${esc(p.predictor ?? '—')} · ${p.supervisor === undefined ? '—' : p.supervisor ? 'on' : 'off'}</td>
          <td class="num">${fixed(feed?.rms, 3)}</td>
          <td class="num">${fixed(feed?.max, 3)}</td>
          <td class="num">${fixed(point?.rms, 4)}</td>
        </tr>`;
      })
      .join('');
    q<HTMLElement>('[data-role="empty"]').hidden = page.total > 0;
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
  q('[data-act="refresh"]').addEventListener('click', () => void load());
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
