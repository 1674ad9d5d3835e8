// The time axis the curve editor and the dope sheet share: the visible range (the model's `view`)
// between a left and a right margin of a canvas; and what both panes are built on (TimePane).

import { Layered } from "./layered.js";

export class TimeAxis {
  /** `view`: {t0, t1} (shared), margins in CSS pixels, `width()`: the canvas's width (as last drawn). */
  constructor(view, left, right, width) {
    this.view = view;
    this.left = left;
    this.right = right;
    this.width = width;
  }

  get span() {
    return this.width() - this.left - this.right;
  }

  x(t) {
    return this.left + ((t - this.view.t0) / (this.view.t1 - this.view.t0)) * this.span;
  }

  timeAt(x) {
    return this.view.t0 + ((x - this.left) / this.span) * (this.view.t1 - this.view.t0);
  }

  /** Seconds covered by `pixels` pixels. */
  seconds(pixels) {
    return (pixels / this.span) * (this.view.t1 - this.view.t0);
  }

  /** Zoom about the time under `x` by `factor` (> 1: out). */
  zoom(x, factor) {
    const t = this.timeAt(x);
    this.view.t0 = t + (this.view.t0 - t) * factor;
    this.view.t1 = t + (this.view.t1 - t) * factor;
  }

  inside(x) {
    return x >= this.left && x <= this.width() - this.right;
  }
}

/** A canvas drawn in layers over the shared time axis: the curve editor's and the dope sheet's common part. */
export class TimePane {
  /** `actions`: the edits and view changes the pane asks for (see main.js); margins in CSS pixels. */
  constructor(canvas, model, actions, left, right) {
    this.canvas = canvas;
    this.layers = new Layered(canvas);
    this.axis = new TimeAxis(model.view, left, right, () => this.place.width);
    this.model = model;
    this.actions = actions;
    this.changed = true;
    this.head = Object.assign(document.createElement("div"), { className: "playhead" });
    this.headAt = "";
    this.measure();
    canvas.after(this.head);
  }

  /** Note where the canvas lies in its pane and its size: the time axis and the play head use these, as
   * drawn (so placing the play head reads no layout). */
  measure() {
    const canvas = this.canvas;
    this.place = { left: canvas.offsetLeft, top: canvas.offsetTop, width: canvas.clientWidth, height: this.height };
  }

  /** Draw the canvas's layers (see Layered) at its size now. */
  drawLayers(key, under, over) {
    this.measure();
    this.layers.draw(key, under, over);
  }

  /** Put the play head over time `t` (its line ends `bottom` px above the canvas's foot). The line is an
   * element moved by the compositor, so playing redraws no canvas of the pane and reads no layout. */
  placeHead(t, bottom = 0) {
    const x = this.x(t), shown = this.axis.inside(x), { left, top, height } = this.place;
    const at = shown ? `${left + x}|${top}|${height - bottom}` : "";
    if (at === this.headAt) return;
    this.headAt = at;
    this.head.hidden = !shown;
    if (!shown) return;
    this.head.style.transform = `translate(${left + x - 0.75}px, ${top}px)`;
    this.head.style.height = `${height - bottom}px`;
  }

  get width() { return this.canvas.clientWidth; }
  get height() { return this.canvas.clientHeight; }

  x(t) {
    return this.axis.x(t);
  }

  timeAt(x) {
    return this.axis.timeAt(x);
  }

  /** Canvas pixels [x, y] of a pointer event. */
  local(event) {
    const box = this.canvas.getBoundingClientRect();
    return [event.clientX - box.left, event.clientY - box.top];
  }

  /** Page x of time `t` (on the ruler). */
  pageX(t) {
    return this.canvas.getBoundingClientRect().left + this.x(t);
  }
}
