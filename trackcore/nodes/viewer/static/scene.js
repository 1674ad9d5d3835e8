// What one picture holds: instance arrays for joints and bones, meshes with their model matrices, lines.

import { grid, niceStep } from "./geometry.js";
import { fromRigid } from "./mat.js";
import { INSTANCE } from "./renderer.js";

const PALETTE = [[0.78, 0.82, 0.88], [0.95, 0.75, 0.55], [0.62, 0.86, 0.68], [0.85, 0.68, 0.9]];
const JOINT = [0.98, 0.72, 0.25], FOOT = [1.0, 0.42, 0.2], EFFECTOR = [0.35, 0.8, 0.85], SKIN = [0.76, 0.66, 0.6];
const HIGHLIGHT = [0.55, 1.0, 0.45], TARGET = [1, 1, 1];
const NONE = new Set();
const WORLD = fromRigid([1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0]);

/** The bone colour of the k-th figure. */
export function boneColor(k) {
  return PALETTE[k % PALETTE.length];
}

/** The largest figure's size (the scale of the grid and of the camera's fit). */
export function sceneSize(figures) {
  let size = 0;
  for (const figure of figures.values()) size = Math.max(size, figure.size);
  return size || 2;
}

function instances(list, point) {
  const out = new Float32Array(list.length * INSTANCE);
  list.forEach((item, k) => out.set(point(item), k * INSTANCE));
  return out;
}

function join(parts) {
  const out = new Float32Array(parts.reduce((n, p) => n + p.length, 0));
  let at = 0;
  for (const p of parts) {
    out.set(p, at);
    at += p.length;
  }
  return out;
}

function skeleton(figure, joints, bones) {
  const r = figure.size, lit = figure.highlight || NONE;
  joints.push(instances(figure.joints, (i) => [...figure.position(i), 0, 0, 0, (lit.has(i) ? 0.024 : 0.014) * r,
    ...(lit.has(i) ? HIGHLIGHT : JOINT)]));
  joints.push(instances(figure.effectors, (i) => [...figure.position(i), 0, 0, 0, (lit.has(i) ? 0.02 : 0.011) * r,
    ...(lit.has(i) ? HIGHLIGHT : figure.feet.has(i) ? FOOT : EFFECTOR)]));
  bones.push(instances(figure.segments, ([p, c]) => {
    const a = figure.position(p), b = figure.position(c);
    const length = Math.hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    return [...a, ...b, Math.min(0.1 * length, 0.02 * r), ...figure.color];
  }));
}

function axes(figure, lines) {
  const length = 0.08 * figure.size, w = figure.world;
  for (const i of figure.free) {
    const p = figure.position(i), o = 12 * i;
    for (let k = 0; k < 3; k++) {
      const color = [0, 0, 0];
      color[k] = 1;
      lines.push(new Float32Array([...p, ...color,
        p[0] + length * w[o + k], p[1] + length * w[o + 3 + k], p[2] + length * w[o + 6 + k], ...color]));
    }
  }
}

/** Each of a figure's targets (the IK target): a white marker with its three axes. */
function targets(figure, joints, lines) {
  const length = 0.08 * figure.size;
  for (const m of figure.targets.values()) {
    const p = [m[3], m[7], m[11]];
    joints.push(new Float32Array([...p, 0, 0, 0, 0.018 * figure.size, ...TARGET]));
    for (let k = 0; k < 3; k++) {
      const color = [0, 0, 0];
      color[k] = 1;
      lines.push(new Float32Array([...p, ...color, p[0] + length * m[k], p[1] + length * m[4 + k],
        p[2] + length * m[8 + k], ...color]));
    }
  }
}

/** The scene of `figures` (posed), the floor grid under `centre`; `show` = {skeleton, mesh}.
 * A figure's `highlight` (a Set of node indices) draws those joints larger and in green, its `targets` (the
 * goals its generator publishes, the IK target) as white markers with their axes; `extra` adds
 * instance arrays of `joints` and `lines` (the studio's constraints and targets). */
export function buildScene(figures, centre, show, extra = { joints: [], lines: [] }) {
  const joints = [...extra.joints], bones = [], meshes = [], lines = [...extra.lines];
  lines.push(grid(centre[0], centre[2], niceStep(sceneSize(figures) / 4), 12));
  for (const figure of figures.values()) {
    if (show.skeleton) skeleton(figure, joints, bones);
    axes(figure, lines);
    targets(figure, joints, lines);
    for (const part of figure.rigid) {
      meshes.push({ mesh: part.mesh, model: fromRigid(figure.world, 12 * part.node), color: figure.color });
    }
    if (show.mesh && figure.skin) meshes.push({ mesh: figure.skin.mesh, model: WORLD, color: SKIN });
  }
  return { joints: join(joints), bones: join(bones), meshes, lines: join(lines) };
}
