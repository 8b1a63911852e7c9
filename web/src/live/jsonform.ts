// A form generated from a JSON document, so the tuning panel follows whatever the
// console's GET returns: numbers and booleans become labelled inputs, nested objects
// become groups, sibling objects with the same keys (or an array of them) become one
// table, arrays of scalars become a row of inputs. Units come from the key's suffix.
// `read()` rebuilds the same document from the inputs, with its original types.

import { h } from '../dom';
import { parseNumber } from './numbers';

export type Json = number | boolean | string | null | Json[] | { [key: string]: Json };
type Path = (string | number)[];
type JsonObject = { [key: string]: Json };

const UNITS: [string, string][] = [
  ['_per_s2', '1/s²'],
  ['_per_s', '1/s'],
  ['_mm_s', 'mm/s'],
  ['_m_s2', 'm/s²'],
  ['_m_s', 'm/s'],
  ['_rad_s', 'rad/s'],
  ['_mm', 'mm'],
  ['_m', 'm'],
  ['_us', 'µs'],
  ['_ms', 'ms'],
  ['_s', 's'],
  ['_deg', '°'],
  ['_rad', 'rad'],
  ['_hz', 'Hz'],
  ['_n', 'N'],
  ['_pct', '%'],
];
const GREEK: Record<string, string> = { gamma: 'γ', delta: 'δ', epsilon: 'ε', sigma: 'σ', lambda: 'λ', tau: 'τ', alpha: 'α', beta: 'β' };

/** A key's label and unit: `gamma_per_s` → `γ`, `1/s`. */
export function labelOf(key: string): { label: string; unit: string } {
  let stem = key;
  let unit = '';
  for (const [suffix, u] of UNITS) {
    if (key.endsWith(suffix) && key.length > suffix.length) {
      stem = key.slice(0, -suffix.length);
      unit = u;
      break;
    }
  }
  const label = stem
    .split('_')
    .map((w) => GREEK[w] ?? w)
    .join(' ');
  return { label, unit };
}

const isScalar = (v: Json): v is number | boolean | string => typeof v === 'number' || typeof v === 'boolean' || typeof v === 'string';
const isObject = (v: Json): v is JsonObject => typeof v === 'object' && v !== null && !Array.isArray(v);
const isFlat = (v: Json): v is JsonObject => isObject(v) && Object.values(v).every(isScalar);
const keysOf = (v: JsonObject) => Object.keys(v).join(',');

interface Leaf {
  path: Path;
  input: HTMLInputElement;
  kind: 'number' | 'boolean' | 'string';
  original: string | boolean;
}

export class JsonForm {
  private leaves: Leaf[] = [];
  private source: JsonObject = {};

  /** @param readOnly top-level keys shown elsewhere and never sent. */
  constructor(private readonly readOnly: Set<string>) {}

  /** Builds the inputs for a document. */
  render(doc: JsonObject): HTMLElement {
    this.leaves = [];
    this.source = structuredClone(doc);
    const editable: JsonObject = {};
    for (const [k, v] of Object.entries(doc)) if (!this.readOnly.has(k)) editable[k] = v;
    return h('div', { class: 'jsonform' }, ...this.objectBody(editable, []));
  }

  private objectBody(obj: JsonObject, path: Path): HTMLElement[] {
    const out: HTMLElement[] = [];
    const scalars: HTMLElement[] = [];
    const entries = Object.entries(obj);
    for (let i = 0; i < entries.length; i++) {
      const [key, value] = entries[i];
      if (isScalar(value)) {
        scalars.push(this.scalarField(key, value, [...path, key]));
      } else if (value === null) {
        scalars.push(h('div', { class: 'jf-field' }, h('span', { class: 'flabel' }, labelOf(key).label), h('span', { class: 'muted' }, '—')));
      } else if (isFlat(value)) {
        // Siblings with the same keys (initial, min, max) share one table.
        const rows: [string, JsonObject][] = [[key, value]];
        while (i + 1 < entries.length && isFlat(entries[i + 1][1]) && keysOf(entries[i + 1][1] as JsonObject) === keysOf(value)) {
          i++;
          rows.push([entries[i][0], entries[i][1] as JsonObject]);
        }
        out.push(
          this.table(
            rows.length > 1 ? '' : key,
            rows.map(([k, v]) => [labelOf(k).label, v, [...path, k]]),
          ),
        );
      } else if (Array.isArray(value) && value.length > 0 && value.every(isFlat) && value.every((v) => keysOf(v) === keysOf(value[0]))) {
        out.push(
          this.table(
            key,
            value.map((v, j) => [String(j + 1), v, [...path, key, j]]),
          ),
        );
      } else if (Array.isArray(value) && value.every(isScalar)) {
        const { label, unit } = labelOf(key);
        out.push(
          h(
            'fieldset',
            { class: 'jf-group' },
            h('legend', {}, label, unit ? h('span', { class: 'unit' }, ` ${unit}`) : ''),
            h('div', { class: 'jf-row' }, ...value.map((v, j) => this.scalarField(String(j + 1), v, [...path, key, j], ''))),
          ),
        );
      } else if (isObject(value)) {
        out.push(h('fieldset', { class: 'jf-group' }, h('legend', {}, labelOf(key).label), ...this.objectBody(value, [...path, key])));
      } else {
        out.push(h('div', { class: 'jf-field muted' }, `${key}: not editable here`));
      }
    }
    if (scalars.length) out.unshift(h('div', { class: 'jf-row' }, ...scalars));
    return out;
  }

  private table(title: string, rows: [string, JsonObject, Path][]): HTMLElement {
    const cols = Object.keys(rows[0][1]);
    const head = h(
      'tr',
      {},
      h('th', {}, title ? labelOf(title).label : ''),
      ...cols.map((c) => {
        const { label, unit } = labelOf(c);
        return h('th', { title: c }, label, unit ? h('span', { class: 'unit' }, ` ${unit}`) : '');
      }),
    );
    const body = rows.map(([label, obj, path]) =>
      h('tr', {}, h('th', {}, label), ...cols.map((c) => h('td', {}, this.input(obj[c] as number | boolean | string, [...path, c])))),
    );
    return h('table', { class: 'jf-table' }, h('thead', {}, head), h('tbody', {}, ...body));
  }

  private scalarField(key: string, value: number | boolean | string, path: Path, unitKey = key): HTMLElement {
    const { label, unit } = labelOf(unitKey || key);
    return h(
      'label',
      { class: 'jf-field', title: path.join('.') },
      h('span', { class: 'flabel' }, unitKey ? label : key),
      this.input(value, path),
      unit ? h('span', { class: 'unit' }, unit) : '',
    );
  }

  private input(value: number | boolean | string, path: Path): HTMLInputElement {
    const kind = typeof value as Leaf['kind'];
    const attrs = { 'data-path': path.join('.'), name: path.join('.') };
    const input =
      kind === 'boolean'
        ? h('input', { ...attrs, type: 'checkbox', checked: value as boolean })
        : h('input', { ...attrs, type: 'text', inputmode: kind === 'number' ? 'decimal' : undefined, value: String(value), size: 8 });
    this.leaves.push({ path, input, kind, original: kind === 'boolean' ? (value as boolean) : String(value) });
    return input;
  }

  /** Whether any input differs from the rendered document. */
  changed(): boolean {
    return this.leaves.some((l) => (l.kind === 'boolean' ? l.input.checked !== l.original : l.input.value !== l.original));
  }

  /** The document as the inputs say, without the read-only keys, or what is malformed. */
  read(): { value: JsonObject } | { errors: string[] } {
    const doc = structuredClone(this.source);
    for (const k of this.readOnly) delete doc[k];
    const errors: string[] = [];
    for (const l of this.leaves) {
      let v: Json;
      if (l.kind === 'boolean') v = l.input.checked;
      else if (l.kind === 'string') v = l.input.value;
      else {
        const r = parseNumber(l.input.value);
        if ('error' in r) {
          l.input.setAttribute('aria-invalid', 'true');
          l.input.title = r.error;
          errors.push(`${l.path.join('.')}: ${r.error}`);
          continue;
        }
        l.input.removeAttribute('aria-invalid');
        l.input.removeAttribute('title');
        v = r.value;
      }
      const changed = l.kind === 'boolean' ? l.input.checked !== l.original : l.input.value !== l.original;
      l.input.classList.toggle('changed', changed);
      set(doc, l.path, v);
    }
    return errors.length ? { errors } : { value: doc };
  }
}

/** Puts `v` at `path` in `doc`, whose containers along it exist (read() clones the
 * rendered document, and every path is one of its leaves). */
function set(doc: JsonObject, path: Path, v: Json): void {
  let at = doc as Json[] | JsonObject;
  for (const p of path.slice(0, -1)) at = (at as Record<string | number, Json>)[p] as Json[] | JsonObject;
  (at as Record<string | number, Json>)[path[path.length - 1]] = v;
}
