// The 3D view: the edited figure at the play head, live figures of the bus beside it, constraints and
// targets; drawn with the viewer's renderer, camera, kinematics and scene (one code base).

import { attachControls, Camera } from "/static/camera.js";
import { Figure } from "/static/figure.js";
import { transform } from "/static/mat.js";
import { Renderer } from "/static/renderer.js";
import { boneColor, buildScene, sceneSize } from "/static/scene.js";
import { circle, constraintLines, sphereAt } from "./shapes.js";

const PICK_RADIUS = 14;  // CSS pixels
const LIVE_COLOR = [0.62, 0.86, 0.68];

export class View3D {
  constructor(canvas, { isOwnedElsewhere, onPick }) {
    this.canvas = canvas;
    this.renderer = new Renderer(canvas);
    this.camera = new Camera();
    this.figure = null;
    this.live = new Map();  // bus figures: name -> Figure
    this.constraints = [];
    this.targets = [];  // points drawn as markers: [{position, color}]
    this.markers = () => [];  // more markers, asked for at each drawing (after the live figures are posed)
    this.changed = true;
    this.viewProjection = null;
    this.fitted = false;
    this.drawn = 0;
    this.following = true;  // keep the camera's target over the figure's root (its height stays)
    attachControls(canvas, this.camera, isOwnedElsewhere);
    let down = null;
    canvas.addEventListener("pointerdown", (event) => { down = { x: event.clientX, y: event.clientY }; });
    canvas.addEventListener("pointerup", (event) => {
      if (!down || isOwnedElsewhere(event) || event.button !== 0) return;
      const moved = Math.hypot(event.clientX - down.x, event.clientY - down.y);
      down = null;
      if (moved < 4) onPick(this.pick(event.clientX, event.clientY), this.floorPoint(event.clientX, event.clientY));
    });
  }

  /** A new figure to edit (from the session's skeleton fields). */
  setFigure(skeleton) {
    this.figure = new Figure(skeleton);
    this.figure.color = boneColor(0);
    this.figure.rigid = this.meshes(this.figure);
    this.fitted = false;
    this.changed = true;
  }

  meshes(figure) {
    return figure.rigidMeshes.map(([node, i]) => {
      const mesh = this.renderer.createMesh(new Uint32Array(node.mesh.faces.flat()), node.mesh.vertices.length);
      this.renderer.updateMesh(mesh, new Float32Array(node.mesh.vertices.flat()));
      return { node: i, mesh };
    });
  }

  /** A live figure's skeleton (a bus message's fields); the same layout again is ignored. */
  addLive(fields) {
    const held = this.live.get(fields.figure);
    if (held && held.layout === fields.layout) return;
    const figure = new Figure(fields);
    figure.color = LIVE_COLOR;
    figure.rigid = this.meshes(figure);
    this.live.set(fields.figure, figure);
  }

  setPose(values) {
    this.figure.setPose(values);
    if (!this.fitted) this.fit();
    if (this.following) this.camera.follow(this.figure.position(this.figure.root));
    this.changed = true;
  }

  highlight(nodes) {
    if (!this.figure) return;
    this.figure.highlight = new Set(nodes.map((n) => this.figure.node(n)).filter((i) => i >= 0));
    this.changed = true;
  }

  /** Look at the middle of the figure's box, far enough to see all of it. */
  fit() {
    if (!this.figure) return;
    const low = [Infinity, Infinity, Infinity], high = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < this.figure.model.count; i++) {
      this.figure.position(i).forEach((v, k) => { low[k] = Math.min(low[k], v); high[k] = Math.max(high[k], v); });
    }
    const size = Math.max(high[0] - low[0], high[1] - low[1], high[2] - low[2]) || this.figure.size;
    this.camera.reset(low.map((v, k) => (v + high[k]) / 2), size);
    this.fitted = true;
  }

  /** Draw if anything changed (or `force`); returns true when a picture was drawn. */
  draw(force = false) {
    let changed = this.renderer.resize() || this.camera.changed || this.changed || force;
    for (const figure of this.live.values()) changed = figure.update() || changed;
    if (!changed || !this.figure) return false;
    const figures = new Map([[this.figure.name, this.figure]]);
    for (const [name, figure] of this.live) if (figure.drawn) figures.set(`live:${name}`, figure);
    const size = sceneSize(figures), targets = [...this.targets, ...this.markers()];
    const extra = { joints: targets.map((t) => sphereAt(t.position, 0.02 * size, t.color)),
      lines: this.constraints.flatMap((c) => constraintLines(c, this.camera.target, size)) };
    for (const target of targets) extra.lines.push(circle(target.position, 0.05 * size, target.color));
    this.viewProjection = this.camera.matrix(this.canvas.width / this.canvas.height);
    this.renderer.draw(this.viewProjection, this.camera.light(), buildScene(figures, this.camera.target,
      { skeleton: true, mesh: true }, extra));
    this.camera.changed = this.changed = false;
    this.drawn++;
    return true;
  }

  /** CSS pixels from the canvas's top left of a world point, as last drawn (null if behind the eye). */
  project(point) {
    if (!this.viewProjection) return null;
    const [x, y, , w] = transform(this.viewProjection, point);
    if (w <= 0) return null;
    return { x: ((x / w + 1) / 2) * this.canvas.clientWidth, y: ((1 - y / w) / 2) * this.canvas.clientHeight };
  }

  /** Page pixels of a node of the edited figure (null if unknown or outside the view). */
  jointAt(name) {
    const i = this.figure ? this.figure.node(name) : -1;
    if (i < 0) return null;
    const p = this.project(this.figure.position(i)), box = this.canvas.getBoundingClientRect();
    if (!p || p.x < 0 || p.y < 0 || p.x > box.width || p.y > box.height) return null;
    return { x: box.left + p.x, y: box.top + p.y };
  }

  /** The joint or effector of the edited figure nearest a click, within PICK_RADIUS: its name (a joint's
   * is its group's, as a person names it: "LeftFoot", drawn at its last node "LeftFoot.Xrotation"). */
  pick(clientX, clientY) {
    if (!this.figure) return null;
    const box = this.canvas.getBoundingClientRect(), x = clientX - box.left, y = clientY - box.top;
    const names = this.figure.model.names, heads = new Map();
    for (const group of this.figure.hierarchy.groups || []) heads.set(group.frame, names[group.nodes[0]]);
    let best = null, distance = PICK_RADIUS;
    for (const i of [...this.figure.joints, ...this.figure.effectors]) {
      const p = this.project(this.figure.position(i));
      const d = p ? Math.hypot(p.x - x, p.y - y) : Infinity;
      if (d < distance) {
        distance = d;
        best = heads.get(i) || names[i];
      }
    }
    return best;
  }

  /** Where the ray under the pointer meets the floor y = 0 (null when it does not). */
  floorPoint(clientX, clientY) {
    const box = this.canvas.getBoundingClientRect();
    const nx = (2 * (clientX - box.left)) / box.width - 1, ny = 1 - (2 * (clientY - box.top)) / box.height;
    const eye = this.camera.eye(), inverse = invert(this.viewProjection);
    if (!inverse) return null;
    const far = unproject(inverse, nx, ny);
    const direction = [far[0] - eye[0], far[1] - eye[1], far[2] - eye[2]];
    if (Math.abs(direction[1]) < 1e-9) return null;
    const s = -eye[1] / direction[1];
    return s > 0 ? [eye[0] + s * direction[0], 0, eye[2] + s * direction[2]] : null;
  }
}

function unproject(m, x, y) {
  const p = [0, 1, 2, 3].map((r) => m[r] * x + m[4 + r] * y + m[8 + r] * 1 + m[12 + r]);
  return [p[0] / p[3], p[1] / p[3], p[2] / p[3]];
}

/** The inverse of a column-major 4x4 matrix (null when singular). */
function invert(m) {
  if (!m) return null;
  const a = Array.from(m), out = new Array(16).fill(0);
  for (let i = 0; i < 4; i++) out[5 * i] = 1;
  for (let col = 0; col < 4; col++) {
    let pivot = col;
    for (let r = col + 1; r < 4; r++) if (Math.abs(a[4 * col + r]) > Math.abs(a[4 * col + pivot])) pivot = r;
    if (Math.abs(a[4 * col + pivot]) < 1e-12) return null;
    for (let c = 0; c < 4; c++) {
      [a[4 * c + col], a[4 * c + pivot]] = [a[4 * c + pivot], a[4 * c + col]];
      [out[4 * c + col], out[4 * c + pivot]] = [out[4 * c + pivot], out[4 * c + col]];
    }
    const d = a[4 * col + col];
    for (let c = 0; c < 4; c++) { a[4 * c + col] /= d; out[4 * c + col] /= d; }
    for (let r = 0; r < 4; r++) {
      if (r === col) continue;
      const f = a[4 * col + r];
      for (let c = 0; c < 4; c++) { a[4 * c + r] -= f * a[4 * c + col]; out[4 * c + r] -= f * out[4 * c + col]; }
    }
  }
  return out;
}
