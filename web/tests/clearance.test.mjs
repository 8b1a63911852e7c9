// src/scene/clearance.ts on textbook cases, in node (no browser): the module is
// transpiled with the project's own TypeScript and imported from memory.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import ts from 'typescript';
import { webRoot } from './harness.mjs';

const source = readFileSync(join(webRoot, 'src/scene/clearance.ts'), 'utf8');
const js = ts.transpileModule(source, { compilerOptions: { module: ts.ModuleKind.ES2022, target: ts.ScriptTarget.ES2022 } }).outputText;
const { segmentDistance, legGaps } = await import(`data:text/javascript;base64,${Buffer.from(js).toString('base64')}`);

const close = (actual, expected, what) => assert.ok(Math.abs(actual - expected) < 1e-9, `${what}: ${actual}, expected ${expected}`);

/** Both orders of the segments, and each segment's ends swapped: the same distance. */
function distanceEveryWay(p1, q1, p2, q2) {
  const all = [
    segmentDistance(p1, q1, p2, q2),
    segmentDistance(q1, p1, p2, q2),
    segmentDistance(p1, q1, q2, p2),
    segmentDistance(p2, q2, p1, q1),
    segmentDistance(q2, p2, q1, p1),
  ];
  for (const d of all) close(d, all[0], 'order of the ends');
  return all[0];
}

test('skew segments: the common normal between their interiors', () => {
  // Along x at z = 0, along y at z = 1, crossing over the origin.
  close(distanceEveryWay([-1, 0, 0], [1, 0, 0], [0, -1, 1], [0, 1, 1]), 1, 'x under y');
  // A skew pair at an angle: x-axis and the line (t, t, 2) — the normal is z, length 2.
  close(distanceEveryWay([-3, 0, 0], [3, 0, 0], [-1, -1, 2], [1, 1, 2]), 2, 'x under a diagonal');
  // Skew lines whose closest points lie off both segments: an end against an end.
  close(distanceEveryWay([2, 0, 0], [3, 0, 0], [0, 2, 1], [0, 3, 1]), Math.hypot(2, 2, 1), 'ends only');
});

test('parallel segments: overlapping at their offset, apart from end to end', () => {
  close(distanceEveryWay([0, 0, 0], [4, 0, 0], [1, 2, 0], [3, 2, 0]), 2, 'side by side');
  close(distanceEveryWay([0, 0, 0], [4, 0, 0], [3, 0, 3], [9, 0, 3]), 3, 'partly overlapping');
  close(distanceEveryWay([0, 0, 0], [1, 0, 0], [4, 0, 0], [6, 0, 0]), 3, 'collinear, apart');
  close(distanceEveryWay([0, 0, 0], [1, 0, 0], [3, 4, 0], [5, 4, 0]), Math.hypot(2, 4), 'parallel, apart');
  // Anti-parallel (directions opposed) is the same case.
  close(distanceEveryWay([0, 0, 0], [4, 0, 0], [3, 0, 1], [1, 0, 1]), 1, 'anti-parallel');
});

test('crossing segments meet: distance zero', () => {
  close(distanceEveryWay([-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0]), 0, 'an X');
  close(distanceEveryWay([0, 0, 0], [2, 2, 2], [2, 0, 0], [0, 2, 2]), 0, 'crossing mid-way in 3D');
  close(distanceEveryWay([0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 5, 0]), 0, 'sharing an end');
});

test('an end against the interior of the other segment', () => {
  // A T: the stem ends 0.5 below the bar's middle.
  close(distanceEveryWay([-2, 0, 0], [2, 0, 0], [0, 0, -0.5], [0, 0, -3]), 0.5, 'a T');
  // The second segment's end nearest to a point inside the first, not at its end.
  close(distanceEveryWay([0, 0, 0], [10, 0, 0], [3, 1, 0], [3, 5, 5]), 1, 'an end over the bar');
  // Lines crossing beyond one segment's end: that end against the other's interior.
  close(distanceEveryWay([0, 0, 0], [0, 1, 0], [-1, 3, 0], [1, 3, 0]), 2, 'short of the crossing');
  // A segment of zero length is a point.
  close(distanceEveryWay([0, 0, 0], [4, 0, 0], [2, 3, 0], [2, 3, 0]), 3, 'a point over the bar');
  close(distanceEveryWay([1, 1, 1], [1, 1, 1], [1, 1, 4], [1, 1, 4]), 3, 'two points');
});

test('leg gaps: axis distance less a diameter, the closest pair named', () => {
  const legs = [
    [
      [0, 0, 0],
      [0, 0, -1],
    ],
    [
      [0.1, 0, 0],
      [0.1, 0, -1],
    ], // 100 mm from leg 0
    [
      [1, 0, 0],
      [1, 0, -1],
    ],
    [
      [1, 0.08, 0],
      [1, 0.07, -1],
    ], // 70 mm from leg 2 at its far end
  ];
  const g = legGaps(legs, 60);
  assert.deepEqual(g.pair, [2, 3]);
  assert.ok(Math.abs(g.minGapMm - 10) < 1e-9, `smallest gap ${g.minGapMm}`);
  assert.ok(Math.abs(g.gapsMm[0 * 4 + 1] - 40) < 1e-9, `legs 0 and 1: ${g.gapsMm[1]}`);
});
