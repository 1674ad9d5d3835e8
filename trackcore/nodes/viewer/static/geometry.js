// Unit shapes drawn once per joint or bone (instanced), and the floor grid.

/** A UV sphere of radius 1: interleaved position and normal (they are equal), triangle list. */
export function sphere(slices = 14, stacks = 9) {
  const data = [];
  const point = (i, j) => {
    const theta = (j / stacks) * Math.PI, phi = (i / slices) * 2 * Math.PI;
    const p = [Math.sin(theta) * Math.cos(phi), Math.cos(theta), Math.sin(theta) * Math.sin(phi)];
    return [...p, ...p];
  };
  for (let j = 0; j < stacks; j++) {
    for (let i = 0; i < slices; i++) {
      const a = point(i, j), b = point(i + 1, j), c = point(i + 1, j + 1), d = point(i, j + 1);
      data.push(...a, ...b, ...c, ...a, ...c, ...d);
    }
  }
  return new Float32Array(data);
}

/** An octahedral bone from (0,0,0) to (0,1,0), widest (radius 1) at y = 0.15; flat normals. */
export function bone() {
  const base = [0, 0, 0], tip = [0, 1, 0];
  const ring = [[1, 0.15, 0], [0, 0.15, -1], [-1, 0.15, 0], [0, 0.15, 1]];
  const data = [];
  const face = (a, b, c) => {
    const u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]], v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    const n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    const len = Math.hypot(...n);
    for (const p of [a, b, c]) data.push(...p, n[0] / len, n[1] / len, n[2] / len);
  };
  for (let i = 0; i < 4; i++) {
    const r0 = ring[i], r1 = ring[(i + 1) % 4];
    face(base, r1, r0);
    face(tip, r0, r1);
  }
  return new Float32Array(data);
}

/** Lines of the floor y = 0 around (cx, cz): `cells` cells of `step` each way; position and colour. */
export function grid(cx, cz, step, cells) {
  const data = [];
  const x0 = Math.round(cx / step) * step, z0 = Math.round(cz / step) * step;
  const half = cells * step;
  for (let k = -cells; k <= cells; k++) {
    const major = Math.round((x0 / step) + k) % 5 === 0;
    const shade = major ? 0.42 : 0.3;
    data.push(x0 + k * step, 0, z0 - half, shade, shade, shade, x0 + k * step, 0, z0 + half, shade, shade, shade);
    const majorZ = Math.round((z0 / step) + k) % 5 === 0;
    const shadeZ = majorZ ? 0.42 : 0.3;
    data.push(x0 - half, 0, z0 + k * step, shadeZ, shadeZ, shadeZ, x0 + half, 0, z0 + k * step, shadeZ, shadeZ, shadeZ);
  }
  return new Float32Array(data);
}

/** A step of 1, 2 or 5 times a power of ten near `size`. */
export function niceStep(size) {
  const power = 10 ** Math.floor(Math.log10(size));
  const ratio = size / power;
  return power * (ratio < 1.5 ? 1 : ratio < 3.5 ? 2 : ratio < 7.5 ? 5 : 10);
}
