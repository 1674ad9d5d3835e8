// The track panel: value and slope curves of the chosen DOFs over the last seconds, keys marked.
// Rotational DOFs are shown in degrees (slopes in degrees per second), translational ones in the figure's units.

import { niceStep } from "./geometry.js";

const WINDOW = 5;
const COLORS = ["#f4a259", "#5bc0eb", "#9bc53d", "#e55934", "#c77dff", "#fde74c"];
const DEGREES = 180 / Math.PI;

export class TrackPanel {
  constructor(canvas) {
    this.canvas = canvas;
    this.context = canvas.getContext("2d", { willReadFrequently: true });
    this.changed = true;
  }

  resize() {
    const ratio = window.devicePixelRatio || 1;
    const width = Math.round(this.canvas.clientWidth * ratio), height = Math.round(this.canvas.clientHeight * ratio);
    if (this.canvas.width !== width || this.canvas.height !== height) {
      this.canvas.width = width;
      this.canvas.height = height;
      this.changed = true;
    }
    return ratio;
  }

  /** Draw the curves of `dofs` (column indices) of `figure` (or an empty panel). */
  draw(figure, dofs) {
    const ratio = this.resize();
    const g = this.context, w = this.canvas.width, h = this.canvas.height;
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.fillStyle = "#15181c";
    g.fillRect(0, 0, w, h);
    g.scale(ratio, ratio);
    const width = w / ratio, height = h / ratio;
    if (!figure || !dofs.length || !figure.history.count) {
      g.fillStyle = "#8a939e";
      g.font = "12px sans-serif";
      g.fillText(figure ? "choose DOFs on the left to see their tracks" : "no figure on the bus yet", 12, 20);
      return;
    }
    const history = figure.history, newest = history.t[history.slot(0)];
    const frames = [];
    for (let age = 0; age < history.count; age++) {
      const s = history.slot(age);
      if (history.t[s] < newest - WINDOW) break;
      frames.push(s);
    }
    frames.reverse();
    const legend = 18, half = (height - legend) / 2;
    const plots = [
      { top: legend, label: "value", data: history.values, scale: (d) => (figure.rotational[d] ? DEGREES : 1) },
      { top: legend + half, label: "slope /s", data: history.slopes, scale: (d) => (figure.rotational[d] ? DEGREES : 1) },
    ];
    for (const plot of plots) this.plot(g, plot, figure, dofs, frames, newest, width, half);
    g.font = "11px sans-serif";
    let x = 8;
    dofs.forEach((d, k) => {
      const label = `${figure.dofs[d]} (${figure.rotational[d] ? "deg" : figure.hierarchy.units || "units"})`;
      g.fillStyle = COLORS[k % COLORS.length];
      g.fillText(label, x, 12);
      x += g.measureText(label).width + 14;
    });
    g.fillStyle = "#8a939e";
    const keys = history.keysSeen ? "\u25c6 keys" : "keys: not published by the source";
    g.fillText(`${keys} \u00b7 t = ${newest.toFixed(2)} s`, Math.max(x, width - 230), 12);
  }

  plot(g, plot, figure, dofs, frames, newest, width, height) {
    const left = 52, right = 8, top = plot.top + 4, bottom = plot.top + height - 16;
    const d0 = figure.dofs.length;
    let low = Infinity, high = -Infinity;
    for (const d of dofs) {
      const scale = plot.scale(d);
      for (const s of frames) {
        const v = plot.data[s * d0 + d] * scale;
        if (v < low) low = v;
        if (v > high) high = v;
      }
    }
    if (!(high > low)) { low -= 1; high += 1; }
    const pad = 0.08 * (high - low);
    low -= pad; high += pad;
    const x = (t) => left + ((t - (newest - WINDOW)) / WINDOW) * (width - left - right);
    const y = (v) => bottom - ((v - low) / (high - low)) * (bottom - top);
    g.strokeStyle = "#2a2f36";
    g.fillStyle = "#8a939e";
    g.font = "10px sans-serif";
    g.lineWidth = 1;
    const step = niceStep((high - low) / 4);
    for (let v = Math.ceil(low / step) * step; v <= high; v += step) {
      g.beginPath(); g.moveTo(left, y(v)); g.lineTo(width - right, y(v)); g.stroke();
      g.fillText(Number(v.toPrecision(4)).toString(), 4, y(v) + 3);
    }
    for (let t = Math.ceil(newest - WINDOW); t <= newest; t++) {
      g.beginPath(); g.moveTo(x(t), top); g.lineTo(x(t), bottom); g.stroke();
      g.fillText(`${t}s`, x(t) + 2, bottom + 11);
    }
    g.fillText(plot.label, left + 4, top + 10);
    dofs.forEach((d, k) => {
      const scale = plot.scale(d);
      g.strokeStyle = g.fillStyle = COLORS[k % COLORS.length];
      g.lineWidth = 1.5;
      g.beginPath();
      frames.forEach((s, i) => {
        const px = x(figure.history.t[s]), py = y(plot.data[s * d0 + d] * scale);
        if (i) g.lineTo(px, py); else g.moveTo(px, py);
      });
      g.stroke();
      if (plot.label !== "value") return;
      for (const s of frames) {
        if (!figure.history.keyed[s * d0 + d]) continue;
        const px = x(figure.history.t[s]), py = y(plot.data[s * d0 + d] * scale);
        g.beginPath();
        g.moveTo(px, py - 3.5); g.lineTo(px + 3.5, py); g.lineTo(px, py + 3.5); g.lineTo(px - 3.5, py);
        g.fill();
      }
    });
  }
}

/** The `count` DOFs (columns) of `figure` that moved most in its history, rotational ones first. */
export function liveliest(figure, count = 3) {
  const history = figure.history, d0 = figure.dofs.length, ranges = [];
  for (let d = 0; d < d0; d++) {
    let low = Infinity, high = -Infinity;
    for (let age = 0; age < history.count; age++) {
      const v = history.values[history.slot(age) * d0 + d];
      low = Math.min(low, v);
      high = Math.max(high, v);
    }
    ranges.push([figure.rotational[d] ? 1 : 0, high - low, d]);
  }
  ranges.sort((a, b) => b[0] - a[0] || b[1] - a[1]);
  return ranges.slice(0, count).filter((r) => r[1] > 0).map((r) => r[2]);
}
