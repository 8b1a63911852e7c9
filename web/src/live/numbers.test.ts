import { describe, expect, test } from 'vitest';
import { parseNumber } from './numbers';

describe('parseNumber', () => {
  test('decimal forms a person types', () => {
    expect(parseNumber('30')).toEqual({ value: 30 });
    expect(parseNumber(' -8 ')).toEqual({ value: -8 });
    expect(parseNumber('+0.25')).toEqual({ value: 0.25 });
    expect(parseNumber('.5')).toEqual({ value: 0.5 });
    expect(parseNumber('5.')).toEqual({ value: 5 });
    expect(parseNumber('1e-3')).toEqual({ value: 0.001 });
    expect(parseNumber('2E3')).toEqual({ value: 2000 });
  });

  test('a typographic minus (U+2212, as copied from a document) is a minus', () => {
    expect(parseNumber('\u22128')).toEqual({ value: -8 });
    expect(parseNumber('1e\u22122')).toEqual({ value: 0.01 });
  });

  test('empty is required, not zero (Number("") is 0)', () => {
    expect(parseNumber('')).toEqual({ error: 'required' });
    expect(parseNumber('   ')).toEqual({ error: 'required' });
  });

  test('what Number() would take but a person did not mean is refused', () => {
    // JSON cannot carry NaN or Infinity; hex, binary and separators are typing slips.
    for (const text of ['NaN', 'Infinity', '-Infinity', '0x10', '0b1', '1,5', '1 000', '1e', '--1', '5mm', '٣']) {
      expect(parseNumber(text), text).toEqual({ error: 'not a number' });
    }
  });

  test('a number too large for a double is refused, not sent as Infinity', () => {
    expect(parseNumber('1e400')).toEqual({ error: 'too large' });
    expect(parseNumber('-1e400')).toEqual({ error: 'too large' });
  });
});
