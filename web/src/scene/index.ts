// The 3D view of the machine (three.js): the dish, the six towers with their sagging
// cables, the cabin with its attachment rings, the Stewart legs (in a warning colour when
// two come closer than twice the clearance the profile asks), the feed platform with its
// pointing axis, the feed's track on the focal surface and, on demand, the workspace map
// over it. The geometry is `GET /machine`'s. It draws a frame only when a sample arrives,
// the camera moves or the overlay changes — no render loop — so it costs nothing idle.

import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import type { MachineDoc, Profile, Telemetry } from '../api';
import { telemetryNumber } from '../telemetry';
import { h } from '../dom';
import { legGaps, type LegAxis } from './clearance';
import { apply, cableCurve, declinationOf, feedPosition, machine, poseOf, sourceDirection, type Machine, type Pose, type Vec3 } from './geometry';
import { loadWorkspace, workspaceOverlay } from './workspace';

export interface SceneView {
  /** Moves the model to a telemetry sample. */
  update(t: Telemetry): void;
  /** Frees the GPU resources. */
  dispose(): void;
}

const DEG = Math.PI / 180;
const CABLE_POINTS = 24;
const TRAIL_CAPACITY = 20_000;
/** Distance of the camera from the cabin in "follow cabin", m. */
const FOLLOW_DISTANCE_M = 3.2;
const COLOURS = {
  dish: 0x2b3a4a,
  tower: 0x6e7b8b,
  cable: 0xd29922,
  cabin: 0x8fa3b8,
  ring: 0xd29922,
  leg: 0x58a6ff,
  /** A leg of a pair closer than twice the minimum clearance. */
  legWarn: 0xff5a4f,
  plate: 0xd7dee7,
  axis: 0x3fb950,
  track: 0x5b7a99,
  trail: 0xf0883e,
};

function line(points: Vec3[], colour: number, opacity = 1): THREE.Line {
  const g = new THREE.BufferGeometry().setFromPoints(points.map((p) => new THREE.Vector3(...p)));
  const m = new THREE.LineBasicMaterial({ color: colour, transparent: opacity < 1, opacity });
  return new THREE.Line(g, m);
}

function circle(radius: number, z: number, n = 48): Vec3[] {
  return Array.from({ length: n + 1 }, (_, i): Vec3 => {
    const a = (i / n) * 2 * Math.PI;
    return [radius * Math.cos(a), radius * Math.sin(a), z];
  });
}

/** The reflector as a wire cap: meridians and rings of the sphere about O'. */
function dish(m: Machine): THREE.Group {
  const g = new THREE.Group();
  const rc = m.curvatureRadius;
  const half = Math.asin(Math.min(m.aperture / rc, 1));
  const at = (polar: number, az: number): Vec3 => [rc * Math.sin(polar) * Math.cos(az), rc * Math.sin(polar) * Math.sin(az), rc - rc * Math.cos(polar)];
  for (let k = 0; k < 12; k++) {
    const az = (k * Math.PI) / 6;
    g.add(
      line(
        Array.from({ length: 13 }, (_, i) => at((i / 12) * half, az)),
        COLOURS.dish,
      ),
    );
  }
  for (const f of [1 / 3, 2 / 3, 1]) {
    const polar = f * half;
    g.add(
      line(
        Array.from({ length: 73 }, (_, i) => at(polar, (i / 72) * 2 * Math.PI)),
        COLOURS.dish,
      ),
    );
  }
  return g;
}

/** A number on a sprite, drawn on a canvas here (no asset is fetched). */
function label(text: string): THREE.Sprite {
  const c = document.createElement('canvas');
  c.width = c.height = 64;
  const ctx = c.getContext('2d')!;
  ctx.fillStyle = '#d7dee7';
  ctx.font = 'bold 44px sans-serif';
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  ctx.fillText(text, 32, 34);
  const s = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(c), depthTest: false }));
  s.scale.set(2.2, 2.2, 1);
  return s;
}

function towers(m: Machine): THREE.Group {
  const g = new THREE.Group();
  const material = new THREE.MeshLambertMaterial({ color: COLOURS.tower });
  m.anchors.forEach((a, k) => {
    const h = a[2] - m.rimHeight;
    const c = new THREE.Mesh(new THREE.CylinderGeometry(0.18, 0.35, h, 6), material);
    c.rotation.x = Math.PI / 2; // the cylinder's axis is its Y; ours is Z
    c.position.set(a[0], a[1], m.rimHeight + h / 2);
    g.add(c);
    const l = label(String(k + 1));
    l.position.set(a[0] * 1.08, a[1] * 1.08, a[2] + 1.5);
    g.add(l);
  });
  g.add(line(circle(m.aperture, m.rimHeight, 72), COLOURS.dish));
  return g;
}

/** The cabin in its own frame: the dome on its floor, the attachment ring, the joints. */
function cabin(m: Machine): THREE.Group {
  const g = new THREE.Group();
  const dome = new THREE.Mesh(
    new THREE.SphereGeometry(m.cabinRadius, 24, 8, 0, 2 * Math.PI, 0, Math.PI / 2),
    new THREE.MeshLambertMaterial({ color: COLOURS.cabin, transparent: true, opacity: 0.35, side: THREE.DoubleSide, depthWrite: false }),
  );
  dome.rotation.x = Math.PI / 2; // the sphere's pole is its +Y; the dome rises along +Z
  g.add(dome);
  g.add(line(circle(m.cabinRadius, 0), COLOURS.cabin));
  for (const r of m.attachmentRings) g.add(line(circle(r.radius, r.height), COLOURS.ring));
  const joint = new THREE.SphereGeometry(0.025, 8, 6);
  const jm = new THREE.MeshBasicMaterial({ color: COLOURS.leg });
  for (const b of m.base) {
    const s = new THREE.Mesh(joint, jm);
    s.position.set(...b);
    g.add(s);
  }
  return g;
}

/** The feed platform in its own frame: plate, horn, and the pointing axis along +z. */
function feed(m: Machine): THREE.Group {
  const g = new THREE.Group();
  const plate = new THREE.Mesh(
    new THREE.CylinderGeometry(m.platformRadius + 0.02, m.platformRadius + 0.02, 0.02, 24),
    new THREE.MeshLambertMaterial({ color: COLOURS.plate }),
  );
  plate.rotation.x = Math.PI / 2;
  g.add(plate);
  const horn = new THREE.Mesh(new THREE.ConeGeometry(0.07, 0.16, 16, 1, true), new THREE.MeshLambertMaterial({ color: COLOURS.plate, side: THREE.DoubleSide }));
  horn.rotation.x = -Math.PI / 2; // the cone's tip is its +Y; the horn opens downwards
  horn.position.z = -0.09;
  g.add(horn);
  // The feed's z axis, which points at the source (docs/TELEMETRY.md, Conventions).
  g.add(
    line(
      [
        [0, 0, -0.3],
        [0, 0, 2.5],
      ],
      COLOURS.axis,
    ),
  );
  const joint = new THREE.SphereGeometry(0.02, 8, 6);
  const jm = new THREE.MeshBasicMaterial({ color: COLOURS.leg });
  for (const p of m.platform) {
    const s = new THREE.Mesh(joint, jm);
    s.position.set(...p);
    g.add(s);
  }
  return g;
}

function dynamicLine(points: number, colour: number, segments = false): THREE.Line {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(points * 3), 3).setUsage(THREE.DynamicDrawUsage));
  const mat = new THREE.LineBasicMaterial({ color: colour });
  const l = segments ? new THREE.LineSegments(g, mat) : new THREE.Line(g, mat);
  l.frustumCulled = false;
  return l;
}

function setPose(o: THREE.Object3D, pose: Pose): void {
  o.position.set(...pose.p);
  o.quaternion.set(pose.q[1], pose.q[2], pose.q[3], pose.q[0]);
}

const css = (c: number) => `#${c.toString(16).padStart(6, '0')}`;

interface Toolbar {
  root: HTMLElement;
  follow: HTMLButtonElement;
  reset: HTMLButtonElement;
  workspace: HTMLButtonElement | null;
  gap: HTMLElement;
}

function toolbar(container: HTMLElement, m: Machine, withWorkspace: boolean): Toolbar {
  const swatch = (colour: number) => h('i', { style: `--c:${css(colour)}` });
  const follow = h('button', { type: 'button', 'data-act': 'follow', 'aria-pressed': 'false', title: 'Zoom to the cabin and keep it centred' }, 'Follow cabin');
  const reset = h('button', { type: 'button', 'data-act': 'reset', title: 'Back to the whole field' }, 'Whole field');
  const workspace = withWorkspace
    ? h(
        'button',
        {
          type: 'button',
          'data-act': 'workspace',
          'aria-pressed': 'false',
          title: 'The directions the machine can serve (GET /workspace) on the focal surface',
        },
        'Workspace',
      )
    : null;
  const gap = h('span', { class: 'scene-gap', 'data-role': 'gap', title: "The smallest gap between two legs' bodies, as drawn" }, 'closest legs —');
  const legend = h(
    'span',
    { class: 'scene-legend' },
    swatch(COLOURS.cable),
    'cables ',
    swatch(COLOURS.leg),
    'legs ',
    swatch(COLOURS.legWarn),
    `gap < ${2 * m.minClearanceMm} mm `,
    swatch(COLOURS.axis),
    'feed axis ',
    swatch(COLOURS.trail),
    'track ',
    gap,
  );
  const root = h('div', { class: 'scene-tools' }, follow, reset, workspace, legend);
  container.appendChild(root);
  return { root, follow, reset, workspace, gap };
}

export interface SceneOptions {
  /** A "Workspace" toggle that overlays `GET /workspace`'s map (the Machine page's). */
  workspace?: boolean;
}

export function createScene(container: HTMLElement, profile: Profile, doc: MachineDoc, options: SceneOptions = {}): SceneView {
  const m = machine(profile, doc);
  container.classList.add('scene3d');
  let renderer: THREE.WebGLRenderer;
  try {
    // The buffer is kept so a frame can be read back (screenshots, tests) after it is drawn.
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    const note = h('p', { class: 'scene-error' }, `No 3D view: WebGL is not available in this browser (${(e as Error).message}).`);
    container.appendChild(note);
    return { update() {}, dispose: () => note.remove() };
  }
  renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
  renderer.setClearColor(0x0b0e13);
  const canvas = renderer.domElement;
  container.appendChild(canvas);
  const tools = toolbar(container, m, options.workspace ?? false);

  const scene = new THREE.Scene();
  scene.add(new THREE.AmbientLight(0xffffff, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.4);
  sun.position.set(-20, 10, 60);
  scene.add(sun);
  scene.add(dish(m), towers(m));

  const cables = Array.from({ length: 6 }, () => dynamicLine(CABLE_POINTS, COLOURS.cable));
  const legs = dynamicLine(2 * m.base.length, COLOURS.leg, true);
  const legColour = new THREE.BufferAttribute(new Float32Array(6 * m.base.length), 3);
  legs.geometry.setAttribute('color', legColour);
  (legs.material as THREE.LineBasicMaterial).color.set(0xffffff);
  (legs.material as THREE.LineBasicMaterial).vertexColors = true;
  const cabinGroup = cabin(m);
  const feedGroup = feed(m);
  cabinGroup.visible = feedGroup.visible = legs.visible = false;
  for (const c of cables) c.visible = false;
  const track = dynamicLine(241, COLOURS.track);
  const trail = dynamicLine(TRAIL_CAPACITY, COLOURS.trail);
  track.visible = false;
  trail.geometry.setDrawRange(0, 0);
  // The track passes through the feed plate: drawn over it, not hidden under it.
  (trail.material as THREE.LineBasicMaterial).depthTest = false;
  trail.renderOrder = 2;
  scene.add(...cables, legs, cabinGroup, feedGroup, track, trail);

  const camera = new THREE.PerspectiveCamera(40, 1, 0.05, 600);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, canvas);
  const overview = () => {
    camera.position.set(-42, -58, 44);
    controls.target.set(0, 0, 14);
    controls.update();
  };
  overview();

  let raf = 0;
  let frames = 0;
  let disposed = false;
  const render = () => {
    raf = 0;
    if (disposed) return;
    renderer.render(scene, camera);
    frames++;
    container.dataset.frames = String(frames);
  };
  const requestRender = () => {
    if (!raf && !disposed) raf = requestAnimationFrame(render);
  };
  controls.addEventListener('change', requestRender);

  const resize = () => {
    const w = Math.max(container.clientWidth, 1);
    const h = Math.max(container.clientHeight, 1);
    renderer.setSize(w, h, true);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    requestRender();
  };
  const observer = new ResizeObserver(resize);
  observer.observe(container);
  resize();

  // "Follow cabin": the camera keeps its direction and stays FOLLOW_DISTANCE_M away
  // from the point between cabin and feed, moving with it.
  let follow = false;
  let focus: THREE.Vector3 | null = null;
  const setFollow = (on: boolean) => {
    follow = on;
    tools.follow.setAttribute('aria-pressed', String(on));
    container.dataset.follow = String(on);
    if (on && focus) {
      const dir = camera.position.clone().sub(controls.target).normalize();
      controls.target.copy(focus);
      camera.position.copy(focus).addScaledVector(dir, FOLLOW_DISTANCE_M);
    } else if (!on) {
      overview();
    }
    controls.update();
    requestRender();
  };
  tools.follow.addEventListener('click', () => setFollow(!follow));
  tools.reset.addEventListener('click', () => setFollow(false));

  // The track: the focal-surface path of the declination the desired feed points at,
  // computed from §2's formula over a window of hour angles about the current one (the
  // scene does not know the observation's range), and the desired positions seen so far.
  let trackDeclination: number | null = null;
  let trackRange: [number, number] = [0, 0];
  let trailCount = 0;
  let stride = 1;
  let sinceKept = 0;
  const drawTrack = (dec: number, hourAngleDeg: number) => {
    const from = Math.min(-10, hourAngleDeg - 2);
    const to = Math.max(10, hourAngleDeg + 2);
    const pos = track.geometry.getAttribute('position') as THREE.BufferAttribute;
    const n = pos.count;
    for (let i = 0; i < n; i++) {
      const h = (from + ((to - from) * i) / (n - 1)) * DEG;
      pos.setXYZ(i, ...feedPosition(m, sourceDirection(m.latitude, dec, h)));
    }
    pos.needsUpdate = true;
    track.visible = true;
    trackDeclination = dec;
    trackRange = [from, to];
  };
  const addTrail = (p: Vec3) => {
    const pos = trail.geometry.getAttribute('position') as THREE.BufferAttribute;
    if (trailCount > 0) {
      const i = trailCount - 1;
      if (Math.hypot(pos.getX(i) - p[0], pos.getY(i) - p[1], pos.getZ(i) - p[2]) < 5e-4) return;
    }
    if (++sinceKept < stride) return;
    sinceKept = 0;
    if (trailCount === TRAIL_CAPACITY) {
      // Full: keep every other point and from now on half as many.
      for (let i = 0; i < TRAIL_CAPACITY / 2; i++) pos.setXYZ(i, pos.getX(2 * i), pos.getY(2 * i), pos.getZ(2 * i));
      trailCount = TRAIL_CAPACITY / 2;
      stride *= 2;
    }
    pos.setXYZ(trailCount++, ...p);
    pos.needsUpdate = true;
    trail.geometry.setDrawRange(0, trailCount);
  };

  // Leg clearance, from the legs as drawn: every pair's gap, the pairs under the limit
  // in the warning colour, the smallest gap in the legend and the dataset.
  const axes: LegAxis[] = m.base.map((): LegAxis => [
    [0, 0, 0],
    [0, 0, 0],
  ]);
  const gapLimitMm = 2 * m.minClearanceMm;
  const gaps = new Float64Array(axes.length * axes.length);
  const warned = new Array<boolean | null>(axes.length).fill(null); // none coloured yet
  const normal = new THREE.Color(COLOURS.leg);
  const warn = new THREE.Color(COLOURS.legWarn);
  let gapText = '';
  container.dataset.gapLimitMm = String(gapLimitMm);
  const showClearance = () => {
    const n = axes.length;
    const g = legGaps(axes, m.legDiameterMm, gaps);
    for (let i = 0; i < n; i++) {
      let close = false;
      for (let j = 0; j < n; j++) if (j !== i && gaps[Math.min(i, j) * n + Math.max(i, j)] < gapLimitMm) close = true;
      if (close !== warned[i]) {
        warned[i] = close;
        const col = close ? warn : normal;
        legColour.setXYZ(2 * i, col.r, col.g, col.b);
        legColour.setXYZ(2 * i + 1, col.r, col.g, col.b);
        legColour.needsUpdate = true;
        container.dataset.warnedLegs = warned.flatMap((w, k) => (w ? [k + 1] : [])).join(',');
      }
    }
    const [a, b] = [g.pair[0] + 1, g.pair[1] + 1];
    const text = `closest legs ${a}–${b}: ${g.minGapMm.toFixed(1)} mm`;
    if (text !== gapText) {
      gapText = text;
      tools.gap.textContent = text;
      tools.gap.classList.toggle('warn', g.minGapMm < gapLimitMm);
    }
    container.dataset.gapMm = g.minGapMm.toFixed(3);
    container.dataset.gapPair = `${a},${b}`;
    container.dataset.legEnds = JSON.stringify(axes.map(([u, s]) => [...u, ...s].map((v) => Number(v.toFixed(6)))));
  };
  const round = (v: Vec3[]) => v.map((p) => p.map((x) => Number(x.toFixed(6))));
  container.dataset.legs = String(m.base.length);
  container.dataset.joints = JSON.stringify({ base: round(m.base), platform: round(m.platform), attachments: round(m.attachments), anchors: round(m.anchors) });

  // The workspace overlay: fetched the first time it is switched on, then shown or hidden.
  let overlay: THREE.Group | null = null;
  const wsLegend = h('div', { class: 'scene-legend scene-ws-legend', hidden: true });
  container.appendChild(wsLegend);
  container.dataset.workspace = 'off';
  const setWorkspace = async (on: boolean) => {
    const button = tools.workspace!;
    button.setAttribute('aria-pressed', String(on));
    if (!on) {
      if (overlay) overlay.visible = false;
      wsLegend.hidden = true;
      container.dataset.workspace = 'off';
      requestRender();
      return;
    }
    if (!overlay) {
      container.dataset.workspace = 'loading';
      button.setAttribute('aria-busy', 'true');
      wsLegend.hidden = false;
      wsLegend.textContent = 'Workspace: asking the console (about a second the first time)…';
      try {
        const map = await loadWorkspace();
        if (disposed) return;
        if (!overlay) {
          const built = workspaceOverlay(m, map, renderer.getPixelRatio());
          overlay = built.group;
          scene.add(overlay);
          wsLegend.replaceChildren(...built.legend);
          container.dataset.workspacePoints = String(built.points);
        }
      } catch (e) {
        if (disposed) return;
        wsLegend.textContent = `Workspace: ${(e as Error).message}`;
        container.dataset.workspace = 'error';
        button.setAttribute('aria-pressed', 'false');
        return;
      } finally {
        button.removeAttribute('aria-busy');
      }
      // Switched off again while it loaded.
      if (button.getAttribute('aria-pressed') !== 'true') {
        overlay.visible = false;
        wsLegend.hidden = true;
        container.dataset.workspace = 'off';
        return;
      }
    }
    overlay.visible = true;
    wsLegend.hidden = false;
    container.dataset.workspace = 'on';
    requestRender();
  };
  tools.workspace?.addEventListener('click', () => void setWorkspace(tools.workspace!.getAttribute('aria-pressed') !== 'true'));

  let samples = 0;
  const update = (t: Telemetry) => {
    if (disposed) return;
    const c = poseOf(t, 'cabin_meas') ?? poseOf(t, 'cabin_true') ?? poseOf(t, 'cabin_des');
    const f = poseOf(t, 'feed_meas') ?? poseOf(t, 'feed_true') ?? poseOf(t, 'feed_des');
    if (!c) return;
    samples++;
    setPose(cabinGroup, c);
    cabinGroup.visible = true;
    cables.forEach((line, k) => {
      const pos = line.geometry.getAttribute('position') as THREE.BufferAttribute;
      cableCurve(m, m.anchors[k], apply(c, m.attachments[k]), CABLE_POINTS, pos.array as Float32Array);
      pos.needsUpdate = true;
      line.visible = true;
    });
    if (f) {
      setPose(feedGroup, f);
      feedGroup.visible = true;
      const pos = legs.geometry.getAttribute('position') as THREE.BufferAttribute;
      for (let i = 0; i < axes.length; i++) {
        axes[i] = [apply(c, m.base[i]), apply(f, m.platform[i])];
        pos.setXYZ(2 * i, ...axes[i][0]);
        pos.setXYZ(2 * i + 1, ...axes[i][1]);
      }
      pos.needsUpdate = true;
      legs.visible = true;
      showClearance();
    }
    const des = poseOf(t, 'feed_des');
    const ha = telemetryNumber(t, 'hour_angle_deg');
    if (des && Number.isFinite(ha)) {
      const dec = declinationOf(m, des.p);
      if (trackDeclination === null || Math.abs(dec - trackDeclination) > 0.05 * DEG) {
        // Another source: a new track, and the trail starts again.
        trailCount = 0;
        stride = 1;
        trail.geometry.setDrawRange(0, 0);
        drawTrack(dec, ha);
      } else if (ha < trackRange[0] || ha > trackRange[1]) {
        drawTrack(dec, ha);
      }
      addTrail(des.p);
    }
    const middle = new THREE.Vector3(...c.p);
    if (f) middle.add(new THREE.Vector3(...f.p)).multiplyScalar(0.5);
    const first = focus === null;
    focus = middle;
    if (follow && first) {
      setFollow(true);
    } else if (follow) {
      const delta = middle.clone().sub(controls.target);
      camera.position.add(delta);
      controls.target.add(delta);
      controls.update();
    }
    container.dataset.samples = String(samples);
    container.dataset.trail = String(trailCount);
    container.dataset.cabin = c.p.map((v) => v.toFixed(4)).join(',');
    requestRender();
  };

  return {
    update,
    dispose() {
      if (disposed) return;
      disposed = true;
      if (raf) cancelAnimationFrame(raf);
      observer.disconnect();
      controls.dispose();
      scene.traverse((o) => {
        const mesh = o as THREE.Mesh;
        mesh.geometry?.dispose();
        const mats = Array.isArray(mesh.material) ? mesh.material : mesh.material ? [mesh.material] : [];
        for (const mat of mats) {
          (mat as THREE.SpriteMaterial).map?.dispose();
          mat.dispose();
        }
      });
      renderer.dispose();
      renderer.forceContextLoss();
      canvas.remove();
      tools.root.remove();
      wsLegend.remove();
      container.classList.remove('scene3d');
    },
  };
}
