import { describe, expect, test } from 'vitest';
import { duration, fixed, initialGainsText, startTime, stat, trackText } from './format';
import type { Metrics } from '../api';

describe('fixed', () => {
  test('zero is a number, not unknown', () => {
    expect(fixed(0, 3)).toBe('0.000');
    expect(fixed(-1.23456, 2)).toBe('-1.23');
  });
  test('null, undefined, NaN and infinities are a dash', () => {
    for (const v of [null, undefined, NaN, Infinity, -Infinity]) expect(fixed(v, 2)).toBe('—');
  });
});

describe('startTime', () => {
  test('local date and time, zero-padded, months from 1', () => {
    expect(startTime(new Date(2026, 0, 2, 3, 4, 5).getTime())).toBe('2026-01-02 03:04:05');
    expect(startTime(new Date(2026, 11, 31, 23, 59, 59).getTime())).toBe('2026-12-31 23:59:59');
  });
});

describe('duration', () => {
  const profile = { control: { rate_hz: 1000 } };
  test('stored ticks over the control rate', () => {
    expect(duration({ ticks: 1500 }, profile)).toBe('1.5 s');
    expect(duration({ ticks: 1500 }, { control: { rate_hz: 500 } })).toBe('3.0 s');
  });
  test('minutes from a minute on, the seconds zero-padded', () => {
    expect(duration({ ticks: 60_000 }, profile)).toBe('1 min 00 s');
    expect(duration({ ticks: 125_000 }, profile)).toBe('2 min 05 s');
    expect(duration({ ticks: 3_599_000 }, profile)).toBe('59 min 59 s');
  });
});

describe('stat', () => {
  // A run recorded by an older console may lack channels.
  const metrics: Partial<Metrics> = { feed_true_pos_err_mm: { rms: 1.2, max: 3.4 }, feed_true_err_xyz_mm: [{ rms: 1, max: 2 }] };
  test('one channel of the summary', () => {
    expect(stat(metrics, 'feed_true_pos_err_mm')).toEqual({ rms: 1.2, max: 3.4 });
  });
  test('nothing for a missing channel, a per-axis list, or no metrics', () => {
    expect(stat(metrics, 'cabin_true_pos_err_mm')).toBeNull();
    expect(stat(metrics, 'feed_true_err_xyz_mm')).toBeNull();
    expect(stat(null, 'feed_true_pos_err_mm')).toBeNull();
  });
});

describe('trackText', () => {
  test('declination, hour-angle range and feed speed', () => {
    const p = { declination_deg: 30, hour_angle_start_deg: -8, hour_angle_end_deg: 8, feed_speed_mm_s: 5 };
    expect(trackText({ parameters: p })).toBe('σ 30.0°, H -8.00° → 8.00°, 5 mm/s');
  });
  test('no feed speed is the sidereal rate, whether null or absent', () => {
    expect(trackText({ parameters: { feed_speed_mm_s: null } })).toMatch(/, sidereal$/);
    expect(trackText({ parameters: {} })).toBe('σ —°, H —° → —°, sidereal');
  });
});

describe('initialGainsText', () => {
  const k = { kp: 0.5, ki_per_s: 2, kd_s: 0.01 };
  test('six equal legs are said once', () => {
    expect(initialGainsText([k, k, k, k, k, k])).toBe('kp 0.5 · ki 2 /s · kd 0.01 s');
  });
  test('legs that differ are said leg by leg', () => {
    const text = initialGainsText([k, k, { ...k, kp: 0.7 }, k, k, k]);
    expect(text).toContain('leg 3: kp 0.7 · ki 2 /s · kd 0.01 s');
    expect(text.split('; ')).toHaveLength(6);
  });
});
