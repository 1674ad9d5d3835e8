// The time axis the curve editor and the dope sheet share: the visible range (the model's `view`)
// between a left and a right margin of a canvas.

export class TimeAxis {
  /** `view`: {t0, t1} (shared), margins in CSS pixels, `width()`: the canvas's width now. */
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
