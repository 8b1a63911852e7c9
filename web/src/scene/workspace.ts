// The workspace overlay of the 3D view: `GET /workspace`'s map drawn on the focal surface,
// one point per source direction at the feed position it needs — green where the machine
// can serve it (paler as the margin shrinks), elsewhere the colour of the limit that
// refuses it — and the paper's track over it.

import * as THREE from 'three';
import { getWorkspace, type WorkspaceMap } from '../api';
import { h } from '../dom';
import { feedPosition, type Machine, type Vec3 } from './geometry';

const DEG = Math.PI / 180;
/** Feasible, from no margin left (pale) to the most margin of the map (full). */
const FEASIBLE_PALE = '#d3f5d9';
const FEASIBLE_FULL = '#1f9d3a';
const PAPER_TRACK = '#f0f6fc';
const POINT_M = 0.45;
/** The limits `GET /workspace` names; a name not here takes one of `SPARE`. */
const LIMIT_COLOURS: Record<string, string> = {
  'zenith angle': '#6e7681',
  'cable workspace': '#f85149',
  'cable clearance': '#a371f7',
  'cable and cabin shell': '#39c5cf',
  'cable tension low': '#e3b341',
  'cable tension high': '#db61a2',
  'tracker range': '#ffa657',
  'stewart platform': '#388bfd',
};
const SPARE = ['#bf8700', '#8c959f', '#cf222e', '#0550ae', '#116329'];

function limitColour(map: WorkspaceMap, name: string): string {
  if (LIMIT_COLOURS[name]) return LIMIT_COLOURS[name];
  const unknown = map.limits.filter((l) => !LIMIT_COLOURS[l]);
  const i = unknown.indexOf(name);
  return SPARE[(i < 0 ? unknown.length : i) % SPARE.length];
}

let loading: Promise<WorkspaceMap> | null = null;
/** The map, asked for once per page load (it is the profile's and does not change). */
export function loadWorkspace(): Promise<WorkspaceMap> {
  loading ??= getWorkspace().catch((e) => {
    loading = null; // asked again next time
    throw e;
  });
  return loading;
}

/** The unit vector to a source at zenith angle z and azimuth a (from north towards east). */
function direction(zenithDeg: number, azimuthDeg: number): Vec3 {
  const z = zenithDeg * DEG;
  const a = azimuthDeg * DEG;
  // The global frame's y points west: east is −y.
  return [Math.sin(z) * Math.cos(a), -Math.sin(z) * Math.sin(a), Math.cos(z)];
}

/** A white disc on a transparent square, drawn here (no asset is fetched). */
function dot(): THREE.Texture {
  const c = document.createElement('canvas');
  c.width = c.height = 32;
  const ctx = c.getContext('2d')!;
  ctx.fillStyle = '#ffffff';
  ctx.beginPath();
  ctx.arc(16, 16, 15, 0, 2 * Math.PI);
  ctx.fill();
  return new THREE.CanvasTexture(c);
}

export interface WorkspaceOverlay {
  group: THREE.Group;
  /** The legend's entries (lines of the legend's column). */
  legend: (HTMLElement | string)[];
  points: number;
}

/** The overlay's objects for `map`; `pixelRatio` is the renderer's. */
export function workspaceOverlay(m: Machine, map: WorkspaceMap, pixelRatio: number): WorkspaceOverlay {
  const n = map.points.length;
  const position = new Float32Array(3 * n);
  const colour = new Float32Array(3 * n);
  const best = Math.max(0, ...map.points.filter((p) => p.feasible).map((p) => p.margin));
  const pale = new THREE.Color(FEASIBLE_PALE);
  const full = new THREE.Color(FEASIBLE_FULL);
  const c = new THREE.Color();
  const refused = new Map<string, number>();
  map.points.forEach((p, i) => {
    position.set(p.feed_m, 3 * i);
    if (p.feasible) {
      c.copy(pale).lerp(full, best > 0 ? Math.min(Math.max(p.margin / best, 0), 1) : 1);
    } else {
      c.set(limitColour(map, p.limiting));
      refused.set(p.limiting, (refused.get(p.limiting) ?? 0) + 1);
    }
    colour.set([c.r, c.g, c.b], 3 * i);
  });
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(position, 3));
  g.setAttribute('color', new THREE.BufferAttribute(colour, 3));
  // Round dots sized in metres, so they scale as the camera zooms (at the rim the map's
  // azimuths are ~1 m apart, its zenith angles ~0.3 m), within 3 to 10 CSS pixels so the
  // whole field shows them and a close view of the cabin is not buried under them.
  const material = new THREE.PointsMaterial({ size: POINT_M, sizeAttenuation: true, vertexColors: true, map: dot(), alphaTest: 0.5 });
  material.onBeforeCompile = (shader) => {
    shader.uniforms.pointPx = { value: new THREE.Vector2(3 * pixelRatio, 10 * pixelRatio) };
    shader.vertexShader = `uniform vec2 pointPx;\n${shader.vertexShader}`.replace(
      '#include <logdepthbuf_vertex>',
      'gl_PointSize = clamp(gl_PointSize, pointPx.x, pointPx.y);\n#include <logdepthbuf_vertex>',
    );
  };
  const points = new THREE.Points(g, material);
  const group = new THREE.Group();
  group.add(points);
  if (map.paper_track.length > 1) {
    const track = map.paper_track.map((s) => new THREE.Vector3(...feedPosition(m, direction(s.zenith_deg, s.azimuth_deg))));
    const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(track), new THREE.LineBasicMaterial({ color: PAPER_TRACK }));
    // Over the points it runs through, not hidden among them.
    line.material.depthTest = false;
    line.renderOrder = 1;
    group.add(line);
  }
  const swatch = (css: string) => h('i', { style: `--c:${css}` });
  const feasible = n - [...refused.values()].reduce((a, b) => a + b, 0);
  const legend: (HTMLElement | string)[] = [
    h('b', {}, 'Workspace'),
    ` ${n} directions to ${map.max_zenith_deg}° from the zenith`,
    h('span', {}, swatch(`linear-gradient(90deg, ${FEASIBLE_PALE}, ${FEASIBLE_FULL})`), `feasible ${feasible} (paler: less margin)`),
    ...[...refused].sort((a, b) => b[1] - a[1]).map(([name, count]) => h('span', {}, swatch(limitColour(map, name)), `${name} ${count}`)),
  ];
  if (map.paper_track.length > 1) legend.push(h('span', {}, swatch(PAPER_TRACK), "the paper's track"));
  return { group, legend, points: n };
}
