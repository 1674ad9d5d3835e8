// Line drawings of the correction's constraints (floor, plane, sphere, cylinder) and markers for points,
// as arrays for the renderer: lines are position + colour pairs, markers joint instances.

const FLOOR = [0.95, 0.45, 0.35], OBSTACLE = [0.95, 0.6, 0.3];
const SEGMENTS = 40;

function unit(v) {
  const n = Math.hypot(v[0], v[1], v[2]) || 1;
  return [v[0] / n, v[1] / n, v[2] / n];
}

function cross(a, b) {
  return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
}

/** Two unit vectors perpendicular to `normal` and to each other. */
function basis(normal) {
  const n = unit(normal);
  const u = unit(cross(Math.abs(n[1]) < 0.9 ? [0, 1, 0] : [1, 0, 0], n));
  return [u, cross(n, u)];
}

function ring(centre, u, w, radius, color, out) {
  for (let k = 0; k < SEGMENTS; k++) {
    for (const j of [k, k + 1]) {
      const a = (2 * Math.PI * j) / SEGMENTS, c = Math.cos(a) * radius, s = Math.sin(a) * radius;
      out.push(centre[0] + c * u[0] + s * w[0], centre[1] + c * u[1] + s * w[1], centre[2] + c * u[2] + s * w[2], ...color);
    }
  }
}

/** A circle about `centre` in the horizontal plane. */
export function circle(centre, radius, color) {
  const out = [];
  ring(centre, [1, 0, 0], [0, 0, 1], radius, color, out);
  return new Float32Array(out);
}

/** A square grid of `cells` cells through `point`, perpendicular to `normal`, `size` across. */
function patch(point, normal, size, color, out, cells = 8) {
  const [u, w] = basis(normal), half = size / 2;
  for (let k = 0; k <= cells; k++) {
    const f = -half + (size * k) / cells;
    for (const [a, b] of [[u, w], [w, u]]) {
      out.push(...[0, 1, 2].map((i) => point[i] + f * a[i] - half * b[i]), ...color);
      out.push(...[0, 1, 2].map((i) => point[i] + f * a[i] + half * b[i]), ...color);
    }
  }
}

/** Lines drawing one constraint (the page's description of it) near `centre`, for a scene `size` across. */
export function constraintLines(c, centre, size) {
  const out = [];
  if (c.kind === "floor") patch([centre[0], c.height || 0, centre[2]], [0, 1, 0], 1.5 * size, FLOOR, out, 12);
  else if (c.kind === "plane") patch(c.point, c.normal, size, OBSTACLE, out);
  else if (c.kind === "sphere") {
    ring(c.center, [1, 0, 0], [0, 1, 0], c.radius, OBSTACLE, out);
    ring(c.center, [0, 1, 0], [0, 0, 1], c.radius, OBSTACLE, out);
    ring(c.center, [1, 0, 0], [0, 0, 1], c.radius, OBSTACLE, out);
  } else if (c.kind === "cylinder") {
    const axis = unit(c.axis), [u, w] = basis(axis), half = size;
    for (const f of [-half, 0, half]) ring(c.point.map((p, i) => p + f * axis[i]), u, w, c.radius, OBSTACLE, out);
    for (let k = 0; k < 4; k++) {
      const a = (Math.PI * k) / 2, r = [0, 1, 2].map((i) => c.radius * (Math.cos(a) * u[i] + Math.sin(a) * w[i]));
      out.push(...[0, 1, 2].map((i) => c.point[i] + r[i] - half * axis[i]), ...OBSTACLE);
      out.push(...[0, 1, 2].map((i) => c.point[i] + r[i] + half * axis[i]), ...OBSTACLE);
    }
  }
  return out.length ? [new Float32Array(out)] : [];
}

/** One joint-sphere instance (renderer.js INSTANCE layout) at `position`. */
export function sphereAt(position, radius, color) {
  return new Float32Array([...position, 0, 0, 0, radius, ...color]);
}
