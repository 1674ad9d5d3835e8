// The orbit camera: yaw and pitch about a target, a distance; mouse drags orbit and pan, the wheel zooms.

import { cross, lookAt, multiply, perspective } from "./mat.js";

const FOV = (40 * Math.PI) / 180;

export class Camera {
  constructor() {
    this.reset([0, 1, 0], 4);
    this.changed = true;
  }

  /** Look at `target` from the front-right, far enough to see a scene `size` across. */
  reset(target, size) {
    this.target = [...target];
    this.distance = (0.6 * size) / Math.tan(FOV / 2);
    this.yaw = 0.55;
    this.pitch = 0.22;
    this.size = size;
    this.changed = true;
  }

  eye() {
    const c = Math.cos(this.pitch);
    return [this.target[0] + this.distance * c * Math.sin(this.yaw),
      this.target[1] + this.distance * Math.sin(this.pitch),
      this.target[2] + this.distance * c * Math.cos(this.yaw)];
  }

  /** The view-projection matrix for a viewport of `aspect` (width / height). */
  matrix(aspect) {
    const near = this.distance * 0.01, far = this.distance * 50 + this.size * 10;
    return multiply(perspective(FOV, aspect, near, far), lookAt(this.eye(), this.target, [0, 1, 0]));
  }

  /** A light direction (world, unit) from above and to the left of the eye. */
  light() {
    const e = this.eye(), t = this.target;
    const back = [e[0] - t[0], e[1] - t[1], e[2] - t[2]];
    const left = cross([0, 1, 0], back);
    const v = [back[0] + 0.35 * left[0], back[1] + this.distance * 0.6, back[2] + 0.35 * left[2]];
    const n = Math.hypot(...v);
    return new Float32Array(v.map((x) => x / n));
  }

  orbit(dx, dy) {
    this.yaw -= dx * 0.008;
    this.pitch = Math.max(-1.5, Math.min(1.5, this.pitch + dy * 0.008));
    this.changed = true;
  }

  /** Move the target in the screen plane by a drag of (dx, dy) pixels on a viewport `height` tall. */
  pan(dx, dy, height) {
    const scale = (2 * this.distance * Math.tan(FOV / 2)) / height;
    const right = [Math.cos(this.yaw), 0, -Math.sin(this.yaw)];
    const up = [-Math.sin(this.pitch) * Math.sin(this.yaw), Math.cos(this.pitch), -Math.sin(this.pitch) * Math.cos(this.yaw)];
    for (let k = 0; k < 3; k++) this.target[k] += scale * (-dx * right[k] + dy * up[k]);
    this.changed = true;
  }

  zoom(steps) {
    this.distance *= Math.exp(steps * 0.1);
    this.changed = true;
  }

  /** Follow a point over the floor: the target moves with its x and z, keeping its height and the view. */
  follow(point) {
    if (Math.abs(point[0] - this.target[0]) > 1e-9 || Math.abs(point[2] - this.target[2]) > 1e-9) {
      this.target = [point[0], this.target[1], point[2]];
      this.changed = true;
    }
  }
}

/** Mouse controls of `camera` on `element`; drags with `isOwnedElsewhere(event)` true are left alone. */
export function attachControls(element, camera, isOwnedElsewhere) {
  let drag = null;
  element.addEventListener("contextmenu", (event) => event.preventDefault());
  element.addEventListener("pointerdown", (event) => {
    if (isOwnedElsewhere(event)) return;
    const pan = event.button !== 0 || event.shiftKey;
    drag = { x: event.clientX, y: event.clientY, pan };
    element.setPointerCapture(event.pointerId);
  });
  element.addEventListener("pointermove", (event) => {
    if (!drag) return;
    const dx = event.clientX - drag.x, dy = event.clientY - drag.y;
    drag.x = event.clientX;
    drag.y = event.clientY;
    if (drag.pan) camera.pan(dx, dy, element.clientHeight);
    else camera.orbit(dx, dy);
  });
  const end = () => { drag = null; };
  element.addEventListener("pointerup", end);
  element.addEventListener("pointercancel", end);
  element.addEventListener("wheel", (event) => {
    if (isOwnedElsewhere(event)) return;
    event.preventDefault();
    camera.zoom(Math.sign(event.deltaY));
  }, { passive: false });
}
