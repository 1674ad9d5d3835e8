// A 2D canvas drawn in two layers: what changes with the data (kept in an offscreen canvas until its
// key changes) and what moves every frame (the play head, a selection box) drawn over it. Both are
// rastered on the CPU (willReadFrequently): with a software GPU, as on a machine without one, lines and
// text are far cheaper there.

const SOFTWARE = { willReadFrequently: true };

export class Layered {
  constructor(canvas) {
    this.canvas = canvas;
    this.g = canvas.getContext("2d", SOFTWARE);
    this.layer = document.createElement("canvas");
    this.key = "";
  }

  /** Draw: `under(g)` again only when `key` changed, then `over(g)`; both in CSS pixels. */
  draw(key, under, over) {
    const ratio = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(this.canvas.clientWidth * ratio));
    const h = Math.max(1, Math.round(this.canvas.clientHeight * ratio));
    const full = `${key}|${w}|${h}`;
    if (full !== this.key) {
      this.layer.width = w;
      this.layer.height = h;
      const g = this.layer.getContext("2d", SOFTWARE);
      g.setTransform(ratio, 0, 0, ratio, 0, 0);
      under(g);
      this.key = full;
    }
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
    const g = this.g;
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.drawImage(this.layer, 0, 0);
    g.setTransform(ratio, 0, 0, ratio, 0, 0);
    over(g);
  }
}
