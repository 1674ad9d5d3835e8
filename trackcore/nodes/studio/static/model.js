// What the page knows of the session: the figure, every track's keys as the server sent them, the
// history, and what the person has selected. The server is the source of truth: tracks only change
// when a `session` or `update` message says so.

import { evaluate } from "./hermite.js";

const DEGREES = 180 / Math.PI;

function floats(bin) {
  return new Float64Array(bin.slice().buffer);
}

function track(name, fields) {
  const out = { name, t: floats(fields.t), v: floats(fields.v), s: floats(fields.s), m: new Int8Array(fields.m.slice().buffer) };
  if (fields.o) out.o = { t: floats(fields.o.t), v: floats(fields.o.v) };
  return out;
}

/** A track with the keys of a patch (`at`: its first key) in place of its own; the rest is `held`'s. */
function patched(held, fields) {
  const part = track(held.name, fields), out = { name: held.name, t: held.t.slice(), v: held.v.slice(),
    s: held.s.slice(), m: held.m.slice() };
  for (const key of ["t", "v", "s", "m"]) out[key].set(part[key], fields.at);
  if (held.o) out.o = held.o;
  return out;
}

function sameTimes(a, b) {
  if (a.length !== b.length) return false;
  for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) return false;
  return true;
}

export class Model {
  constructor() {
    this.tracks = new Map();
    this.order = [];
    this.skeleton = null;
    this.selected = [];
    this.keys = [];  // selected keys: [{dof, index}]
    this.key = null;  // the key the inspector shows
    this.time = 0;
    this.playing = false;
    this.marks = { left: null, right: null };
    this.history = [];
    this.position = 0;
    this.dirty = false;
    this.file = null;
    this.rate = null;
    this.version = 0;  // bumped whenever tracks change
    this.timing = 0;  // bumped whenever key times change (what the dope sheet and key counts show)
    this.selection = 0;  // bumped whenever the selection changes
    this.live = null;
  }

  /** A whole session: a new figure, new tracks, a new history. */
  open(fields) {
    this.skeleton = fields.skeleton;
    this.figure = fields.figure;
    this.dofs = fields.skeleton.dofs;
    this.pose = fields.pose;
    this.modes = fields.modes;
    this.live = fields.live;
    const nodes = fields.skeleton.hierarchy.nodes;
    this.nodeOf = new Map(nodes.map((node) => [node.name, node]));
    this.rotational = new Map(this.dofs.map((d) => [d, this.nodeOf.get(d).kind !== "translational"]));
    this.dofSet = new Set(this.dofs);
    this.units = fields.skeleton.hierarchy.units || "units";
    this.tracks = new Map();
    for (const [name, data] of Object.entries(fields.tracks)) this.tracks.set(name, track(name, data));
    this.order = fields.order;
    this.selected = this.selected.filter((name) => this.tracks.has(name) || this.dofSet.has(name));
    this.keys = [];
    this.key = null;
    this.state(fields);
    this.version++;
    this.timing++;
    this.selection++;
  }

  /** An update: the tracks that changed, the history, the file. */
  update(fields) {
    let retimed = fields.removed.length > 0;
    for (const [name, data] of Object.entries(fields.tracks)) {
      const held = this.tracks.get(name), updated = data.at === undefined ? track(name, data) : patched(held, data);
      retimed = retimed || !held || !sameTimes(held.t, updated.t);
      this.tracks.set(name, updated);
    }
    for (const name of fields.removed) this.tracks.delete(name);
    if (retimed) this.timing++;
    this.order = fields.order;
    this.state(fields);
    this.keys = this.keys.filter((k) => this.tracks.has(k.dof) && k.index < this.tracks.get(k.dof).t.length);
    if (this.key && !this.keys.some((k) => k.dof === this.key.dof && k.index === this.key.index)) {
      const held = this.tracks.get(this.key.dof);
      if (!held || this.key.index >= held.t.length) this.key = null;
    }
    this.version++;
  }

  state(fields) {
    this.history = fields.history;
    this.position = fields.position;
    this.dirty = fields.dirty;
    this.file = fields.file;
    this.rate = fields.rate;
  }

  /** Every DOF and scalar track by name: the figure's DOFs first, in their order. */
  names() {
    return [...this.dofs, ...this.order.filter((name) => !this.dofSet.has(name))];
  }

  /** Factor from a track's units to what a person reads (degrees for rotations). */
  scale(name) {
    return this.rotational.get(name) ? DEGREES : 1;
  }

  unit(name) {
    return this.rotational.get(name) ? "deg" : this.units;
  }

  /** [start, end] of every key there is (0, 1 for an empty sequence). */
  span() {
    let start = Infinity, end = -Infinity;
    for (const track of this.tracks.values()) {
      start = Math.min(start, track.t[0]);
      end = Math.max(end, track.t[track.t.length - 1]);
    }
    return start <= end ? [start, Math.max(end, start + 1e-3)] : [0, 1];
  }

  /** A time on the frame grid of the sequence's rate (the time itself without one). */
  snap(t) {
    if (!this.rate) return t;
    const start = this.span()[0];
    return start + Math.round((t - start) * this.rate) / this.rate;
  }

  /** Values of every DOF at time `t` (Float64Array in DOF order; a DOF without a track holds its rest pose). */
  values(t) {
    const out = new Float64Array(this.dofs.length);
    this.dofs.forEach((name, d) => {
      const held = this.tracks.get(name);
      out[d] = held ? evaluate(held, t) : this.pose[d];
    });
    return out;
  }

  select(names, additive = false) {
    const chosen = additive ? [...this.selected, ...names.filter((n) => !this.selected.includes(n))] : [...names];
    this.selected = chosen.filter((n) => this.dofSet.has(n) || this.tracks.has(n));
    this.keys = this.keys.filter((k) => this.selected.includes(k.dof));
    if (this.key && !this.selected.includes(this.key.dof)) this.key = null;
    this.selection++;
  }

  toggle(name) {
    this.select(this.selected.includes(name) ? this.selected.filter((n) => n !== name) : [...this.selected, name]);
  }

  selectKeys(keys, additive = false) {
    const seen = new Set(additive ? this.keys.map((k) => `${k.dof}#${k.index}`) : []);
    const out = additive ? [...this.keys] : [];
    for (const k of keys) {
      if (!seen.has(`${k.dof}#${k.index}`)) {
        seen.add(`${k.dof}#${k.index}`);
        out.push(k);
      }
    }
    this.keys = out;
    this.key = out.length ? out[out.length - 1] : null;
    this.selection++;
  }

  isSelectedKey(dof, index) {
    return this.keys.some((k) => k.dof === dof && k.index === index);
  }

  /** The node drawn as the joint of a DOF's group (its frame), or the DOF's node itself. */
  frameOf(dof) {
    const hierarchy = this.skeleton.hierarchy, index = hierarchy.nodes.findIndex((n) => n.name === dof);
    for (const group of hierarchy.groups) {
      if (group.nodes.includes(index)) return hierarchy.nodes[group.frame].name;
    }
    return dof;
  }

  /** Node names of the DOFs of a node's group (a JOINT alone unless `whole`, a NEUTRAL with its joint chain). */
  groupDofs(nodeName, whole = false) {
    const node = this.nodeOf.get(nodeName);
    if (!node) return [];
    if (node.type === "JOINT" && !whole) return [nodeName];
    const hierarchy = this.skeleton.hierarchy, names = hierarchy.nodes.map((n) => n.name);
    const index = names.indexOf(nodeName);
    for (const group of hierarchy.groups) {
      if (group.nodes.includes(index)) {
        return group.nodes.map((i) => hierarchy.nodes[i]).filter((n) => n.type === "JOINT").map((n) => n.name);
      }
    }
    return [];
  }
}
