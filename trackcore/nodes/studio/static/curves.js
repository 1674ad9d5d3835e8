// The curve editor: value curves of the selected tracks with their keys, the selected key's slope
// handles, the slope curves on demand, the play head, and the original samples under a compressed
// track. The pointer picks keys and handles; what they become is the server's to compute.

import { niceStep } from "/static/geometry.js";
import { evaluate, keysIn, sample } from "./hermite.js";
import { TimePane } from "./timeaxis.js";

export const COLORS = ["#f4a259", "#5bc0eb", "#9bc53d", "#e55934", "#c77dff", "#fde74c", "#4ecdc4", "#ff8fab"];
const RULER = 18, LEFT = 56, RIGHT = 10, BOTTOM = 16;
const KEY = 4, NEAR = 7, HANDLE = 42;

export class CurveEditor extends TimePane {
  /** `actions`: the edits and view changes the editor asks for (see main.js). */
  constructor(canvas, model, actions) {
    super(canvas, model, actions, LEFT, RIGHT);
    this.values = [-1, 1];
    this.showSlopes = false;
    this.box = null;  // box selection being dragged: {x0, y0, x1, y1}
    this.drawn = 0;
    this.attach();
  }

  // -- geometry -------------------------------------------------------------------------------------
  plots() {
    const bottom = this.height - BOTTOM;
    if (!this.showSlopes) return { value: [RULER, bottom], slope: null };
    const split = RULER + Math.round((bottom - RULER) * 0.62);
    return { value: [RULER, split - 8], slope: [split + 6, bottom] };
  }

  y(v, range = this.values, plot = this.plots().value) {
    return plot[0] + ((range[1] - v) / (range[1] - range[0])) * (plot[1] - plot[0]);
  }

  valueAt(y) {
    const [top, bottom] = this.plots().value;
    return this.values[1] - ((y - top) / (bottom - top)) * (this.values[1] - this.values[0]);
  }

  inPlot(x, y) {
    const [top, bottom] = this.plots().value;
    return this.axis.inside(x) && y >= top && y <= bottom;
  }

  // -- what is shown --------------------------------------------------------------------------------
  shown() {
    return this.model.selected.filter((name) => this.model.tracks.has(name));
  }

  /** Frame the whole curves of the selected tracks (Home). */
  frame() {
    const names = this.shown();
    if (!names.length) {
      this.values = [-1, 1];
      this.changed = true;
      return;
    }
    let t0 = Infinity, t1 = -Infinity, low = Infinity, high = -Infinity;
    for (const name of names) {
      const track = this.model.tracks.get(name), scale = this.model.scale(name);
      t0 = Math.min(t0, track.t[0]);
      t1 = Math.max(t1, track.t[track.t.length - 1]);
      const start = track.t[0], end = track.t[track.t.length - 1];
      for (const v of sample(track, start, end, 400)) { low = Math.min(low, v * scale); high = Math.max(high, v * scale); }
      for (const v of track.v) { low = Math.min(low, v * scale); high = Math.max(high, v * scale); }
    }
    if (!(t1 > t0)) { t0 -= 0.5; t1 += 0.5; }
    if (!(high > low)) { low -= 1; high += 1; }
    const pad = 0.1 * (high - low), margin = 0.02 * (t1 - t0);
    this.model.view.t0 = t0 - margin;
    this.model.view.t1 = t1 + margin;
    this.values = [low - pad, high + pad];
    this.changed = true;
  }

  /** `{t, v, s, x, y}` of a key (x, y: page pixels, null when it is not drawn in the plot). */
  keyAt(dof, index) {
    const track = this.model.tracks.get(dof);
    if (!track || !(index >= 0 && index < track.t.length)) return null;
    const t = track.t[index], v = track.v[index], s = track.s[index];
    const x = this.x(t), y = this.y(v * this.model.scale(dof));
    const visible = this.shown().includes(dof) && this.inPlot(x, y);
    const box = this.canvas.getBoundingClientRect();
    return { t, v, s, mode: this.model.modes[track.m[index]], x: visible ? box.left + x : null,
      y: visible ? box.top + y : null };
  }

  /** Page pixels of track `dof`'s value curve at time `t` (with `slope`: of its slope curve) as drawn, null
   * when that curve is not shown. */
  curveAt(dof, t, slope = false) {
    const track = this.model.tracks.get(dof), plots = this.plots(), names = this.shown();
    if (!track || !names.includes(dof) || (slope && !plots.slope)) return null;
    const v = evaluate(track, t, slope) * this.model.scale(dof), box = this.canvas.getBoundingClientRect();
    const y = slope ? this.y(v, this.slopeRange(names), plots.slope) : this.y(v, this.values, plots.value);
    return { x: box.left + this.x(t), y: box.top + y };
  }

  /** Page pixels of the two ends of the selected key's slope handle (null when it is not shown). */
  handleAt() {
    const ends = this.handleEnds();
    if (!ends) return null;
    const box = this.canvas.getBoundingClientRect();
    const page = ([x, y]) => ({ x: box.left + x, y: box.top + y });
    return { key: page(ends.key), left: page(ends.left), right: page(ends.right) };
  }

  // -- drawing --------------------------------------------------------------------------------------
  draw() {
    const key = [this.model.version, this.model.selection, this.model.view.t0, this.model.view.t1, ...this.values,
      this.showSlopes, this.model.key && `${this.model.key.dof}#${this.model.key.index}`].join("|");
    this.drawLayers(key, (g) => this.drawLayer(g), (g) => this.drawOverlay(g));
    this.changed = false;
    this.drawn++;
  }

  placeHead(t) {
    super.placeHead(t, BOTTOM);
  }

  drawLayer(g) {
    const width = this.width, height = this.height, plots = this.plots();
    g.fillStyle = "#15181c";
    g.fillRect(0, 0, width, height);
    g.fillStyle = "#1d2127";
    g.fillRect(0, 0, width, RULER);
    this.grid(g, plots.value, this.values, true);
    const names = this.shown();
    if (!names.length) {
      g.fillStyle = "#8a939e";
      g.font = "12px sans-serif";
      g.fillText("select tracks (the track list, the hierarchy or a joint in the 3D view) to edit their curves",
        LEFT + 8, RULER + 24);
      return;
    }
    names.forEach((name, k) => this.curve(g, name, COLORS[k % COLORS.length], plots.value));
    if (plots.slope) {
      const range = this.slopeRange(names);
      this.grid(g, plots.slope, range, false);
      names.forEach((name, k) => this.slopeCurve(g, name, COLORS[k % COLORS.length], plots.slope, range));
      g.fillStyle = "#8a939e";
      g.fillText("slope /s", LEFT + 4, plots.slope[0] + 10);
    }
    g.font = "11px sans-serif";
    let x = LEFT + 6;
    names.forEach((name, k) => {
      const label = `${name} (${this.model.unit(name)})`;
      g.fillStyle = COLORS[k % COLORS.length];
      g.fillText(label, x, RULER + 13);
      x += g.measureText(label).width + 14;
    });
    this.handles(g);
  }

  grid(g, plot, range, times) {
    const [top, bottom] = plot, width = this.width;
    g.strokeStyle = "#2a2f36";
    g.fillStyle = "#8a939e";
    g.font = "10px sans-serif";
    g.lineWidth = 1;
    const step = niceStep((range[1] - range[0]) / 5);
    for (let v = Math.ceil(range[0] / step) * step; v <= range[1]; v += step) {
      const y = this.y(v, range, plot);
      g.beginPath(); g.moveTo(LEFT, y); g.lineTo(width - RIGHT, y); g.stroke();
      g.fillText(Number(v.toPrecision(4)).toString(), 4, y + 3);
    }
    if (!times) return;
    const { t0, t1 } = this.model.view;
    const tstep = niceStep((t1 - t0) / 8);
    for (let t = Math.ceil(t0 / tstep) * tstep; t <= t1; t += tstep) {
      const x = this.x(t);
      g.beginPath(); g.moveTo(x, RULER); g.lineTo(x, this.height - BOTTOM); g.stroke();
      g.fillText(`${Number(t.toPrecision(6))}s`, x + 2, RULER - 5);
    }
  }

  curve(g, name, color, plot) {
    const track = this.model.tracks.get(name), scale = this.model.scale(name);
    const { t0, t1 } = this.model.view, width = this.width - LEFT - RIGHT;
    const count = Math.max(2, Math.round(width));
    g.save();
    g.beginPath();
    g.rect(LEFT, plot[0], width, plot[1] - plot[0]);
    g.clip();
    const values = sample(track, t0, t1, count);
    g.strokeStyle = color;
    g.lineWidth = 1.6;
    g.beginPath();
    values.forEach((v, i) => {
      const x = LEFT + (width * i) / (count - 1), y = this.y(v * scale, this.values, plot);
      if (i) g.lineTo(x, y); else g.moveTo(x, y);
    });
    g.stroke();
    if (track.o) this.originals(g, track.o, scale, plot);
    const [first, last] = keysIn(track, t0, t1);
    if (last - first + 1 <= width / (2 * KEY + 2)) {
      for (let i = first; i <= last; i++) {
        const x = this.x(track.t[i]), y = this.y(track.v[i] * scale, this.values, plot);
        const chosen = this.model.isSelectedKey(name, i);
        g.fillStyle = chosen ? "#ffffff" : color;
        g.fillRect(x - KEY, y - KEY, 2 * KEY, 2 * KEY);
        g.strokeStyle = "#15181c";
        g.strokeRect(x - KEY, y - KEY, 2 * KEY, 2 * KEY);
      }
    }
    g.restore();
  }

  originals(g, original, scale, plot) {
    const { t0, t1 } = this.model.view;
    const [first, last] = keysIn(original, t0, t1);
    if (last < first) return;
    const dots = last - first + 1 <= (this.width - LEFT) / 3;
    g.strokeStyle = "rgba(235, 238, 242, 0.75)";
    g.lineWidth = 1;
    g.beginPath();
    for (let i = Math.max(0, first - 1); i <= Math.min(original.t.length - 1, last + 1); i++) {
      const x = this.x(original.t[i]), y = this.y(original.v[i] * scale, this.values, plot);
      if (dots) { g.moveTo(x + 1.8, y); g.arc(x, y, 1.8, 0, 2 * Math.PI); }
      else if (i > first - 1) g.lineTo(x, y); else g.moveTo(x, y);
    }
    g.stroke();
  }

  slopeRange(names) {
    let low = Infinity, high = -Infinity;
    const { t0, t1 } = this.model.view;
    for (const name of names) {
      const scale = this.model.scale(name);
      for (const s of sample(this.model.tracks.get(name), t0, t1, 300, true)) {
        low = Math.min(low, s * scale);
        high = Math.max(high, s * scale);
      }
    }
    if (!(high > low)) { low -= 1; high += 1; }
    const pad = 0.08 * (high - low);
    return [low - pad, high + pad];
  }

  slopeCurve(g, name, color, plot, range) {
    const track = this.model.tracks.get(name), scale = this.model.scale(name);
    const { t0, t1 } = this.model.view, width = this.width - LEFT - RIGHT, count = Math.max(2, Math.round(width));
    const slopes = sample(track, t0, t1, count, true);
    g.strokeStyle = color;
    g.lineWidth = 1.2;
    g.beginPath();
    slopes.forEach((s, i) => {
      const x = LEFT + (width * i) / (count - 1), y = this.y(s * scale, range, plot);
      if (i) g.lineTo(x, y); else g.moveTo(x, y);
    });
    g.stroke();
  }

  /** The two ends of the selected key's slope handle in canvas pixels (null when not shown). */
  handleEnds() {
    const key = this.model.key;
    if (!key || !this.shown().includes(key.dof)) return null;
    const track = this.model.tracks.get(key.dof);
    if (!track || key.index >= track.t.length) return null;
    const scale = this.model.scale(key.dof), [top, bottom] = this.plots().value;
    const x = this.x(track.t[key.index]), y = this.y(track.v[key.index] * scale);
    if (!this.inPlot(x, y)) return null;
    const perTime = 1 / this.axis.seconds(1);
    const perValue = (bottom - top) / (this.values[1] - this.values[0]);
    const dx = 1, dy = (-track.s[key.index] * scale * perValue) / perTime, n = Math.hypot(dx, dy);
    return { key: [x, y], left: [x - (HANDLE * dx) / n, y - (HANDLE * dy) / n], right: [x + (HANDLE * dx) / n, y + (HANDLE * dy) / n] };
  }

  handles(g) {
    const ends = this.handleEnds();
    if (!ends) return;
    g.strokeStyle = "#e8eaed";
    g.fillStyle = "#e8eaed";
    g.lineWidth = 1;
    g.beginPath();
    g.moveTo(...ends.left);
    g.lineTo(...ends.right);
    g.stroke();
    for (const end of [ends.left, ends.right]) {
      g.beginPath();
      g.arc(end[0], end[1], 3.5, 0, 2 * Math.PI);
      g.fill();
    }
  }

  drawOverlay(g) {
    for (const [mark, label] of [[this.model.marks.left, "TL"], [this.model.marks.right, "TR"]]) {
      if (mark === null) continue;
      const mx = this.x(mark);
      g.strokeStyle = "#ffd166";
      g.setLineDash([4, 3]);
      g.beginPath(); g.moveTo(mx, RULER); g.lineTo(mx, this.height - BOTTOM); g.stroke();
      g.setLineDash([]);
      g.fillStyle = "#ffd166";
      g.fillText(label, mx + 2, this.height - 4);
    }
    if (this.box) {
      const { x0, y0, x1, y1 } = this.box;
      g.strokeStyle = "#9ecbff";
      g.fillStyle = "rgba(120, 170, 255, 0.12)";
      g.fillRect(Math.min(x0, x1), Math.min(y0, y1), Math.abs(x1 - x0), Math.abs(y1 - y0));
      g.strokeRect(Math.min(x0, x1), Math.min(y0, y1), Math.abs(x1 - x0), Math.abs(y1 - y0));
    }
  }

  // -- the pointer ----------------------------------------------------------------------------------
  /** The key nearest canvas point (x, y) within NEAR pixels, among the shown tracks: {dof, index}. */
  keyNear(x, y) {
    let best = null, distance = NEAR;
    const slack = this.axis.seconds(NEAR);
    for (const name of this.shown()) {
      const track = this.model.tracks.get(name), scale = this.model.scale(name);
      const [first, last] = keysIn(track, this.timeAt(x) - slack, this.timeAt(x) + slack);
      for (let i = first; i <= last; i++) {
        const d = Math.hypot(this.x(track.t[i]) - x, this.y(track.v[i] * scale) - y);
        if (d < distance) { distance = d; best = { dof: name, index: i }; }
      }
    }
    return best;
  }

  keysInBox({ x0, y0, x1, y1 }) {
    const out = [];
    const [ta, tb] = [this.timeAt(Math.min(x0, x1)), this.timeAt(Math.max(x0, x1))];
    for (const name of this.shown()) {
      const track = this.model.tracks.get(name), scale = this.model.scale(name);
      const [first, last] = keysIn(track, ta, tb);
      for (let i = first; i <= last; i++) {
        const y = this.y(track.v[i] * scale);
        if (y >= Math.min(y0, y1) && y <= Math.max(y0, y1)) out.push({ dof: name, index: i });
      }
    }
    return out;
  }

  attach() {
    const canvas = this.canvas;
    let drag = null;
    canvas.addEventListener("contextmenu", (event) => event.preventDefault());
    canvas.addEventListener("pointerdown", (event) => {
      const [x, y] = this.local(event);
      canvas.setPointerCapture(event.pointerId);
      canvas.focus();
      if (event.button !== 0 || event.altKey) {
        drag = { kind: "pan", x, y };
        return;
      }
      if (y < RULER) {
        drag = { kind: "scrub" };
        this.actions.scrub(this.timeAt(x));
        return;
      }
      const ends = this.handleEnds(), near = this.keyNear(x, y);
      const keyDistance = near ? Math.hypot(this.x(this.model.tracks.get(near.dof).t[near.index]) - x,
        this.y(this.model.tracks.get(near.dof).v[near.index] * this.model.scale(near.dof)) - y) : Infinity;
      if (ends) {
        for (const side of ["left", "right"]) {
          const d = Math.hypot(ends[side][0] - x, ends[side][1] - y);
          if (d < NEAR && d < keyDistance) {
            drag = { kind: "slope", key: { ...this.model.key }, side, id: this.actions.dragId() };
            return;
          }
        }
      }
      if (near) {
        if (event.shiftKey) this.model.selectKeys([near], true);
        else if (!this.model.isSelectedKey(near.dof, near.index)) this.model.selectKeys([near]);
        else { this.model.key = near; this.model.selection++; }
        const keys = this.model.keys.map((k) => ({ ...k, v: this.model.tracks.get(k.dof).v[k.index] }));
        drag = { kind: "key", x, y, keys, near, time: event.ctrlKey, moved: false, id: this.actions.dragId() };
        this.changed = true;
        return;
      }
      drag = { kind: "box", additive: event.shiftKey };
      this.box = { x0: x, y0: y, x1: x, y1: y };
      this.changed = true;
    });
    // a drag's moves as soon as they happen (pointerrawupdate) where the browser has them, not at the next frame
    const raw = "onpointerrawupdate" in window;
    const editing = () => drag && (drag.kind === "key" || drag.kind === "slope");
    canvas.addEventListener("pointerrawupdate", (event) => {
      if (!editing()) return;
      const [x, y] = this.local(event);
      if (drag.kind === "key") this.dragKeys(drag, x, y, event);
      else this.dragSlope(drag, x, y, event);
    });
    canvas.addEventListener("pointermove", (event) => {
      if (!drag || (raw && editing())) return;
      const [x, y] = this.local(event);
      if (drag.kind === "pan") this.pan(x - drag.x, y - drag.y, drag);
      else if (drag.kind === "scrub") this.actions.scrub(this.timeAt(x));
      else if (drag.kind === "box") {
        this.box.x1 = x;
        this.box.y1 = y;
        this.changed = true;
      } else if (drag.kind === "key") this.dragKeys(drag, x, y, event);
      else if (drag.kind === "slope") this.dragSlope(drag, x, y, event);
    });
    const end = () => {
      if (!drag) return;
      if (drag.kind === "box") {
        const { x0, y0, x1, y1 } = this.box;
        const keys = Math.hypot(x1 - x0, y1 - y0) > 3 ? this.keysInBox(this.box) : [];
        if (keys.length || !drag.additive) this.model.selectKeys(keys, drag.additive);
        this.box = null;
        this.changed = true;
      }
      if (drag.id) this.actions.endDrag(drag.id);
      drag = null;
    };
    canvas.addEventListener("pointerup", end);
    canvas.addEventListener("pointercancel", end);
    canvas.addEventListener("wheel", (event) => {
      event.preventDefault();
      const [x, y] = this.local(event), factor = Math.exp(Math.sign(event.deltaY) * 0.15);
      if (event.shiftKey || event.ctrlKey) {
        const v = this.valueAt(y);
        this.values = this.values.map((b) => v + (b - v) * factor);
      }
      if (!event.shiftKey) this.axis.zoom(x, factor);
      this.changed = true;
      this.actions.viewChanged();
    }, { passive: false });
  }

  pan(dx, dy, drag) {
    const view = this.model.view, [top, bottom] = this.plots().value;
    const dt = this.axis.seconds(dx);
    const dv = (dy / (bottom - top)) * (this.values[1] - this.values[0]);
    view.t0 -= dt;
    view.t1 -= dt;
    this.values = [this.values[0] + dv, this.values[1] + dv];
    drag.x += dx;
    drag.y += dy;
    this.changed = true;
    this.actions.viewChanged();
  }

  dragKeys(drag, x, y, event) {
    if (!drag.moved && Math.hypot(x - drag.x, y - drag.y) < 2) return;
    drag.moved = true;
    const delta = this.valueAt(y) - this.valueAt(drag.y);
    if (drag.time && drag.keys.length === 1) {
      const { dof, index, v } = drag.keys[0];
      const to = this.actions.clampTime(dof, index, this.model.snap(this.timeAt(x)));
      this.actions.moveKey(drag.id, dof, index, to, v + delta / this.model.scale(dof), event.timeStamp);
      return;
    }
    const keys = drag.keys.map(({ dof, index, v }) => ({ dof, index, value: v + delta / this.model.scale(dof) }));
    this.actions.setValues(drag.id, keys, event.timeStamp);
  }

  dragSlope(drag, x, y, event) {
    const { dof, index } = drag.key;
    const track = this.model.tracks.get(dof);
    if (!track) return;
    const scale = this.model.scale(dof), t = this.timeAt(x), v = this.valueAt(y);
    const tKey = track.t[index], vKey = track.v[index] * scale;
    const least = this.axis.seconds(1);
    let dt = t - tKey;
    if (Math.abs(dt) < least) dt = drag.side === "left" ? -least : least;
    this.actions.setSlope(drag.id, dof, index, (v - vKey) / dt / scale, event.timeStamp);
  }
}
