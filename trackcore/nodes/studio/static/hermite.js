// Evaluating a track's keys for drawing: cubic Hermite segments with the slopes the server resolved.
// A LINEAR key's outgoing segment is its chord, a STEPPED key holds its value (trackcore/track.py).
// Nothing here edits: the server computes every key; the page only draws between them.

export const LINEAR = 3, STEPPED = 5;

/** The index of the segment holding `t`: the last key at or before it (0 before the first key). */
export function segment(track, t) {
  const times = track.t;
  let low = 0, high = times.length - 1;
  if (t <= times[0]) return 0;
  if (t >= times[high]) return high;
  while (high - low > 1) {
    const mid = (low + high) >> 1;
    if (times[mid] <= t) low = mid; else high = mid;
  }
  return low;
}

/** Value (derivative: false) or derivative of segment `k` of `track` at `t`. */
export function evaluateIn(track, k, t, derivative = false) {
  const { t: times, v, s, m } = track;
  const last = times.length - 1;
  if (t <= times[0] && !derivative) return v[0];
  if (k >= last || t >= times[last]) return derivative ? 0 : v[last];
  if (t < times[0]) return 0;
  const width = times[k + 1] - times[k], u = (t - times[k]) / width;
  let p0 = v[k], p1 = v[k + 1], m0 = s[k], m1 = s[k + 1];
  if (m[k] === STEPPED) return derivative ? 0 : p0;
  if (m[k] === LINEAR) {
    m0 = m1 = (p1 - p0) / width;
  }
  m0 *= width;
  m1 *= width;
  const u2 = u * u, u3 = u2 * u;
  if (derivative) {
    return ((6 * u2 - 6 * u) * p0 + (3 * u2 - 4 * u + 1) * m0 + (6 * u - 6 * u2) * p1 + (3 * u2 - 2 * u) * m1) / width;
  }
  return (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (3 * u2 - 2 * u3) * p1 + (u3 - u2) * m1;
}

/** The track's value (or derivative) at `t`. */
export function evaluate(track, t, derivative = false) {
  return evaluateIn(track, segment(track, t), t, derivative);
}

/** Values at `count` evenly spaced times from `t0` to `t1` (Float64Array), walking the segments once. */
export function sample(track, t0, t1, count, derivative = false) {
  const out = new Float64Array(count);
  const times = track.t;
  let k = segment(track, t0);
  for (let i = 0; i < count; i++) {
    const t = count > 1 ? t0 + ((t1 - t0) * i) / (count - 1) : t0;
    while (k + 1 < times.length - 1 && times[k + 1] <= t) k++;
    out[i] = evaluateIn(track, k, t, derivative);
  }
  return out;
}

/** Index range [first, last] of the keys inside [t0, t1] (first > last when none). */
export function keysIn(track, t0, t1) {
  const times = track.t;
  let low = 0, high = times.length;
  while (low < high) {
    const mid = (low + high) >> 1;
    if (times[mid] < t0) low = mid + 1; else high = mid;
  }
  const first = low;
  high = times.length;
  while (low < high) {
    const mid = (low + high) >> 1;
    if (times[mid] <= t1) low = mid + 1; else high = mid;
  }
  return [first, low - 1];
}
