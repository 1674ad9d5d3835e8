// The time bar and dope sheet: the common time base and every track's keys. Dragging a key moves its
// time: single by default, shift with Shift (the keys after it; with Ctrl too, those before), and
// squeeze-and-stretch between the TL and TR marks when both are set. The server does the retiming.

import { niceStep } from "/static/geometry.js";
import { TimePane } from "./timeaxis.js";
import { keysIn } from "./hermite.js";

const RULER = 20, LABELS = 170, RIGHT = 10, ROW = 15, NEAR = 6;

export class DopeSheet extends TimePane {
  constructor(canvas, model, actions) {
    super(canvas, model, actions, LABELS, RIGHT);
    this.scroll = 0;
    this.instantsVersion = -1;
    this.instants = { t: new Float64Array(0) };
    this.ghost = null;
    this.attach();
  }

  /** Rows: the time base first (dof null), then every track. */
  rows() {
    return [null, ...this.model.order];
  }

  rowY(row) {
    return RULER + (row - this.scroll) * ROW;
  }

  rowAt(y) {
    if (y < RULER) return -1;
    const row = Math.floor((y - RULER) / ROW) + this.scroll;
    return row < this.rows().length ? row : -1;
  }

  /** The instants of the time base (every key time of every track), kept until the tracks change. */
  timeBase() {
    if (this.instantsVersion !== this.model.timing) {
      this.instants = { t: union([...this.model.tracks.values()].map((track) => track.t)) };
      this.instantsVersion = this.model.timing;
    }
    return this.instants;
  }

  keysOf(dof) {
    return dof === null ? this.timeBase() : this.model.tracks.get(dof);
  }

  /** Page pixels and time of key `index` of a track (`dof` null: the time base), null when not in view. */
  keyAt(dof, index) {
    const rows = this.rows(), row = rows.indexOf(dof), keys = this.keysOf(dof);
    if (row < 0 || !keys || !(index >= 0 && index < keys.t.length)) return null;
    const x = this.x(keys.t[index]), y = this.rowY(row) + ROW / 2;
    if (x < LABELS || x > this.width - RIGHT || y < RULER || y > this.height) return null;
    const box = this.canvas.getBoundingClientRect();
    return { t: keys.t[index], x: box.left + x, y: box.top + y };
  }

  draw() {
    const key = [this.model.timing, this.model.selection, this.model.view.t0, this.model.view.t1, this.scroll].join("|");
    this.drawLayers(key, (g) => this.drawLayer(g), (g) => this.drawOverlay(g));
    this.changed = false;
  }

  drawLayer(g) {
    const width = this.width, height = this.height;
    g.fillStyle = "#15181c";
    g.fillRect(0, 0, width, height);
    g.fillStyle = "#1d2127";
    g.fillRect(0, 0, width, RULER);
    g.font = "10px sans-serif";
    const { t0, t1 } = this.model.view, step = niceStep((t1 - t0) / 8);
    g.strokeStyle = "#2a2f36";
    g.fillStyle = "#8a939e";
    for (let t = Math.ceil(t0 / step) * step; t <= t1; t += step) {
      const x = this.x(t);
      if (x < LABELS) continue;
      g.beginPath(); g.moveTo(x, RULER - 6); g.lineTo(x, height); g.stroke();
      g.fillText(`${Number(t.toPrecision(6))}s`, x + 2, RULER - 8);
    }
    const rows = this.rows();
    for (let row = this.scroll; row < rows.length; row++) {
      const y = this.rowY(row);
      if (y > height) break;
      const dof = rows[row], selected = dof !== null && this.model.selected.includes(dof);
      g.fillStyle = selected ? "#243041" : row % 2 ? "#181b20" : "#15181c";
      g.fillRect(0, y, width, ROW);
      g.fillStyle = dof === null ? "#e8eaed" : selected ? "#cfe3ff" : "#aab2bd";
      g.font = dof === null ? "bold 11px sans-serif" : "11px sans-serif";
      g.fillText(dof === null ? "time base" : dof, 6, y + 11, LABELS - 10);
      this.keys(g, this.keysOf(dof), y, dof === null ? "#e8eaed" : selected ? "#9ecbff" : "#c9a227");
    }
  }

  keys(g, keys, y, color) {
    if (!keys) return;
    const { t0, t1 } = this.model.view, span = this.axis.span;
    const [first, last] = keysIn(keys, t0, t1);
    g.fillStyle = color;
    g.beginPath();
    if (last - first + 1 <= span / 9) {
      for (let i = first; i <= last; i++) {
        const x = this.x(keys.t[i]), c = y + ROW / 2;
        g.moveTo(x, c - 4); g.lineTo(x + 4, c); g.lineTo(x, c + 4); g.lineTo(x - 4, c); g.closePath();
      }
    } else {
      let previous = -1;
      for (let i = first; i <= last; i++) {
        const x = Math.floor(this.x(keys.t[i]));
        if (x !== previous) g.rect(x, y + 3, 1, ROW - 6);
        previous = x;
      }
    }
    g.fill();
  }

  drawOverlay(g) {
    const height = this.height;
    for (const [mark, label] of [[this.model.marks.left, "TL"], [this.model.marks.right, "TR"]]) {
      if (mark === null) continue;
      const mx = this.x(mark);
      g.fillStyle = "#ffd166";
      g.beginPath();
      g.moveTo(mx, RULER); g.lineTo(mx - 5, RULER - 8); g.lineTo(mx + 5, RULER - 8);
      g.fill();
      g.fillText(label, mx + 6, RULER - 2);
      g.strokeStyle = "rgba(255, 209, 102, 0.5)";
      g.beginPath(); g.moveTo(mx, RULER); g.lineTo(mx, height); g.stroke();
    }
    if (this.ghost !== null) {
      const gx = this.x(this.ghost);
      g.strokeStyle = "#ffffff";
      g.setLineDash([3, 3]);
      g.beginPath(); g.moveTo(gx, RULER); g.lineTo(gx, height); g.stroke();
      g.setLineDash([]);
    }
  }

  /** The key of row `row` nearest canvas x within NEAR pixels: its index, or -1. */
  keyNear(row, x) {
    const keys = this.keysOf(this.rows()[row]);
    if (!keys) return -1;
    const slack = this.axis.seconds(NEAR);
    const [first, last] = keysIn(keys, this.timeAt(x) - slack, this.timeAt(x) + slack);
    let best = -1, distance = NEAR;
    for (let i = first; i <= last; i++) {
      const d = Math.abs(this.x(keys.t[i]) - x);
      if (d < distance) { distance = d; best = i; }
    }
    return best;
  }

  /** How a drag of the key at `at` retimes: squeeze-stretch inside TL..TR, shift with Shift, else single. */
  mode(at, event) {
    const { left, right } = this.model.marks;
    if (left !== null && right !== null && left < at && at < right) {
      return { mode: "squeeze-stretch", left, right };
    }
    if (event.shiftKey) return { mode: "shift", side: event.ctrlKey ? "before" : "after" };
    return { mode: "single" };
  }

  attach() {
    const canvas = this.canvas;
    let drag = null;
    canvas.addEventListener("pointerdown", (event) => {
      if (event.button !== 0) return;
      const [x, y] = this.local(event);
      canvas.setPointerCapture(event.pointerId);
      canvas.focus();
      if (y < RULER) {
        for (const side of ["left", "right"]) {
          const mark = this.model.marks[side];
          if (mark !== null && Math.abs(this.x(mark) - x) < NEAR) {
            drag = { kind: "mark", side };
            return;
          }
        }
        drag = { kind: "scrub" };
        this.actions.scrub(this.timeAt(x));
        return;
      }
      const row = this.rowAt(y);
      if (row < 0) return;
      const dof = this.rows()[row];
      if (x < LABELS) {
        if (dof !== null) this.actions.selectTrack(dof, event.ctrlKey || event.metaKey);
        return;
      }
      const index = this.keyNear(row, x);
      if (index < 0) return;
      const at = this.keysOf(dof).t[index];
      if (dof !== null) this.model.selectKeys([{ dof, index }]);
      drag = { kind: "key", dof, at, retime: this.mode(at, event), id: this.actions.dragId(), to: at };
    });
    canvas.addEventListener("pointermove", (event) => {
      if (!drag) return;
      const [x] = this.local(event);
      if (drag.kind === "scrub") this.actions.scrub(this.timeAt(x));
      else if (drag.kind === "mark") {
        this.model.marks[drag.side] = this.model.snap(this.timeAt(x));
        this.changed = true;
      } else if (drag.kind === "key") {
        const to = this.model.snap(this.timeAt(x));
        if (to === drag.to) return;
        drag.to = to;
        this.ghost = to;
        this.changed = true;
        if (to !== drag.at) {
          this.actions.retime(drag.id, { ...drag.retime, at: drag.at, to, dofs: drag.dof === null ? null : [drag.dof] },
            event.timeStamp);
        }
      }
    });
    const end = () => {
      if (drag && drag.id) this.actions.endDrag(drag.id);
      drag = null;
      this.ghost = null;
      this.changed = true;
    };
    canvas.addEventListener("pointerup", end);
    canvas.addEventListener("pointercancel", end);
    canvas.addEventListener("wheel", (event) => {
      event.preventDefault();
      if (event.ctrlKey || event.shiftKey) {
        this.axis.zoom(this.local(event)[0], Math.exp(Math.sign(event.deltaY) * 0.15));
        this.actions.viewChanged();
      } else {
        const visible = Math.max(1, Math.floor((this.height - RULER) / ROW));
        const rows = Math.sign(event.deltaY) * Math.max(1, Math.round(Math.abs(event.deltaY) / ROW));
        this.scroll = Math.max(0, Math.min(this.rows().length - visible, this.scroll + rows));
      }
      this.changed = true;
    }, { passive: false });
  }

  /** Scroll so that the row of `dof` is visible. */
  reveal(dof) {
    const row = this.rows().indexOf(dof), visible = Math.max(1, Math.floor((this.height - RULER) / ROW));
    if (row < 0) return;
    if (row < this.scroll + 1 || row >= this.scroll + visible) this.scroll = Math.max(0, row - 1);
    this.changed = true;
  }
}

function same(a, b) {
  if (a.length !== b.length || a[0] !== b[0] || a[a.length - 1] !== b[b.length - 1]) return false;
  for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) return false;
  return true;
}

/** The sorted union of increasing time arrays (tracks keyed alike are merged once). */
function union(arrays) {
  const distinct = [];
  for (const times of arrays) if (!distinct.some((d) => same(d, times))) distinct.push(times);
  if (distinct.length <= 1) return distinct.length ? distinct[0] : new Float64Array(0);
  const all = new Float64Array(distinct.reduce((n, d) => n + d.length, 0));
  let at = 0;
  for (const times of distinct) { all.set(times, at); at += times.length; }
  all.sort();
  let count = 0;
  for (let i = 0; i < all.length; i++) if (i === 0 || all[i] !== all[count - 1]) all[count++] = all[i];
  return all.slice(0, count);
}
