// Reading numbers typed by a person: a typographic minus is a minus, and anything that
// is not plainly a decimal number is refused here (ranges are the console's to check).

const DECIMAL = /^[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?$/;

/** The number typed, or why it is not one. */
export function parseNumber(text: string): { value: number } | { error: string } {
  const t = text.trim().replace(/\u2212/g, '-');
  if (t === '') return { error: 'required' };
  if (!DECIMAL.test(t)) return { error: 'not a number' };
  const value = Number(t);
  return Number.isFinite(value) ? { value } : { error: 'too large' };
}
