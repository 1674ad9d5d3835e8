// One figure of the bus: its skeleton compiled for posing, its newest frame, and the history the track panel draws.

import { compile, pose, position } from "./kinematics.js";
import { float64s } from "./wire.js";

const HISTORY = 4096;
const EFFECTOR_FOOT = /heel|toe/i;

/** The last HISTORY frames received: times, values, slopes and key flags per DOF. */
class History {
  constructor(dofs) {
    this.dofs = dofs;
    this.t = new Float64Array(HISTORY);
    this.values = new Float32Array(HISTORY * dofs);
    this.slopes = new Float32Array(HISTORY * dofs);
    this.keyed = new Uint8Array(HISTORY * dofs);
    this.count = 0;
    this.next = 0;
    this.keysSeen = false;
  }

  clear() {
    this.count = 0;
    this.next = 0;
  }

  /** Slot of the i-th newest-to-oldest frame (0 = newest), or -1. */
  slot(age) {
    return age < this.count ? (this.next - 1 - age + HISTORY) % HISTORY : -1;
  }

  /** Key marks held (DOF samples flagged as keys). */
  keyCount() {
    let count = 0;
    for (let age = 0; age < this.count; age++) {
      const s = this.slot(age);
      for (let d = 0; d < this.dofs; d++) count += this.keyed[s * this.dofs + d];
    }
    return count;
  }

  push(t, values, slopes, keyed) {
    const s = this.next, d = this.dofs;
    this.t[s] = t;
    this.values.set(values, s * d);
    this.slopes.set(slopes, s * d);
    if (keyed) {
      this.keyed.set(keyed, s * d);
      this.keysSeen = true;
    } else {
      this.keyed.fill(0, s * d, (s + 1) * d);
    }
    this.next = (s + 1) % HISTORY;
    this.count = Math.min(this.count + 1, HISTORY);
  }
}

/** A frame's `targets` (name -> 16 float64, a 4x4 world transform row by row) as a Map. */
function targetsOf(targets) {
  return new Map(Object.entries(targets || {}).map(([name, bin]) => [name, float64s(bin)]));
}

export class Figure {
  /** From the fields of a `skeleton/<figure>` message. */
  constructor(skeleton) {
    this.name = skeleton.figure;
    this.layout = skeleton.layout;
    this.dofs = skeleton.dofs;
    this.rate = skeleton.rate;
    this.hierarchy = skeleton.hierarchy;
    this.model = compile(skeleton.hierarchy, skeleton.dofs);
    const nodes = skeleton.hierarchy.nodes, count = nodes.length;
    const byName = new Map(nodes.map((node, i) => [node.name, node]));
    this.rotational = this.dofs.map((name) => byName.get(name).kind !== "translational");
    const children = new Array(count).fill(0);
    for (let i = 0; i < count; i++) if (this.model.parent[i] >= 0) children[this.model.parent[i]]++;
    const rest = this.model.rest;
    this.segments = [];
    for (let i = 0; i < count; i++) {
      const length = Math.hypot(rest[12 * i + 9], rest[12 * i + 10], rest[12 * i + 11]);
      if (this.model.parent[i] >= 0 && length > 0) this.segments.push([this.model.parent[i], i]);
    }
    const groups = skeleton.hierarchy.groups || [];
    const leaf = (i) => nodes[i].type === "NEUTRAL" && children[i] === 0;
    const joints = new Set(groups.length ? groups.map((g) => g.frame) : this.segments.flat().filter((i) => !leaf(i)));
    this.joints = [...joints];
    this.effectors = nodes.map((_, i) => i).filter((i) => leaf(i) && !joints.has(i));
    this.feet = new Set(this.effectors.filter((i) => EFFECTOR_FOOT.test(nodes[i].name)));
    this.free = nodes.map((node, i) => (node.type === "FREE" ? i : -1)).filter((i) => i >= 0);
    this.rigidMeshes = nodes.map((node, i) => [node, i])
      .filter(([node]) => node.type === "FIGURE" && node.mesh && node.mesh.vertices && !node.mesh.weights);
    this.root = groups.length ? groups[0].frame : 0;
    this.values = new Float64Array(this.dofs.length);
    this.world = pose(this.model, this.values);
    this.size = this.measure();
    this.frame = null;
    this.pending = false;
    this.history = new History(this.dofs.length);
    this.lastN = null;
    this.dropped = 0;
    this.received = 0;
    this.drawn = 0;
    this.skin = null;
    this.targets = new Map();  // the goals its generator reaches for, as drawn: name -> 4x4 row-major
  }

  /** The largest extent of the figure in its current pose (its scale for drawing). */
  measure() {
    const low = [Infinity, Infinity, Infinity], high = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < this.model.count; i++) {
      const p = position(this.world, i);
      for (let k = 0; k < 3; k++) {
        low[k] = Math.min(low[k], p[k]);
        high[k] = Math.max(high[k], p[k]);
      }
    }
    return Math.max(high[0] - low[0], high[1] - low[1], high[2] - low[2]) || 1;
  }

  /** Take in the fields of a `frame/<figure>` message; false if it does not fit this skeleton. */
  receive(fields) {
    if (fields.layout !== this.layout || fields.values.length !== 8 * this.dofs.length) return false;
    const values = float64s(fields.values);
    if (this.lastN !== null && fields.n > this.lastN + 1) this.dropped += fields.n - this.lastN - 1;
    const last = this.history.slot(0);
    if (last >= 0 && fields.t < this.history.t[last]) this.history.clear();
    const slopes = fields.velocities ? float64s(fields.velocities) : this.difference(values, fields.t);
    this.history.push(fields.t, values, slopes, fields.keyed || null);
    this.lastN = fields.n;
    this.received++;
    this.frame = { n: fields.n, t: fields.t, stamp: fields.stamp, values, targets: targetsOf(fields.targets) };
    this.pending = true;
    return true;
  }

  difference(values, t) {
    const slopes = new Float64Array(values.length);
    if (!this.frame || t <= this.frame.t) return slopes;
    const dt = t - this.frame.t;
    for (let d = 0; d < values.length; d++) slopes[d] = (values[d] - this.frame.values[d]) / dt;
    return slopes;
  }

  /** Pose the newest frame (called once per drawing, whatever number of frames arrived). */
  update() {
    if (!this.pending) return false;
    this.values = this.frame.values;
    this.targets = this.frame.targets;
    pose(this.model, this.values, this.world);
    this.pending = false;
    this.drawn++;
    return true;
  }

  /** Pose the figure at `values` (in `dofs` order) at once, without a frame message (the studio). */
  setPose(values) {
    this.values = values;
    pose(this.model, values, this.world);
    this.drawn++;
  }

  position(i) {
    return position(this.world, i);
  }

  node(name) {
    const i = this.model.index.get(name);
    return i === undefined ? -1 : i;
  }
}
