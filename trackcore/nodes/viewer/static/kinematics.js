// Forward kinematics of a skeleton message's hierarchy, in the page (docs/wire-format.md, "Pose of a frame").
// A transform is 12 numbers: a row-major 3x3 rotation, then the translation.

const FIXED = 0, ROTATIONAL = 1, TRANSLATIONAL = 2;

function restOf(node) {
  const [x, y, z] = node.offset;
  const m = node.transform;
  if (!m) return [1, 0, 0, 0, 1, 0, 0, 0, 1, x, y, z];
  return [m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
    x + m[0][3], y + m[1][3], z + m[2][3]];
}

/** Arrays for posing `hierarchy` (the skeleton's `hierarchy` map) with values in `dofs` order. */
export function compile(hierarchy, dofs) {
  const nodes = hierarchy.nodes;
  const count = nodes.length;
  const index = new Map(nodes.map((node, i) => [node.name, i]));
  const column = new Map(dofs.map((name, i) => [name, i]));
  const model = {
    count,
    names: nodes.map((node) => node.name),
    types: nodes.map((node) => node.type),
    parent: new Int32Array(count),
    kind: new Int8Array(count),
    dof: new Int32Array(count).fill(-1),
    axis: new Float64Array(3 * count),
    rest: new Float64Array(12 * count),
    index,
  };
  nodes.forEach((node, i) => {
    model.parent[i] = node.parent == null ? -1 : index.get(node.parent);
    model.rest.set(restOf(node), 12 * i);
    if (node.type === "JOINT") {
      const a = node.axis, norm = Math.hypot(a[0], a[1], a[2]);
      model.axis.set([a[0] / norm, a[1] / norm, a[2] / norm], 3 * i);
      model.kind[i] = node.kind === "translational" ? TRANSLATIONAL : ROTATIONAL;
      model.dof[i] = column.get(node.name);
    } else {
      model.kind[i] = FIXED;
    }
  });
  return model;
}

function local(model, values, i, out) {
  const r = model.rest, b = 12 * i;
  for (let k = 0; k < 12; k++) out[k] = r[b + k];
  const kind = model.kind[i];
  if (kind === FIXED) return out;
  const v = values[model.dof[i]], x = model.axis[3 * i], y = model.axis[3 * i + 1], z = model.axis[3 * i + 2];
  if (kind === TRANSLATIONAL) {
    out[9] += v * x; out[10] += v * y; out[11] += v * z;
    return out;
  }
  const c = Math.cos(v), s = Math.sin(v), t = 1 - c;
  const q = [t * x * x + c, t * x * y - s * z, t * x * z + s * y,
    t * x * y + s * z, t * y * y + c, t * y * z - s * x,
    t * x * z - s * y, t * y * z + s * x, t * z * z + c];
  const p = out.slice(0, 9);
  for (let row = 0; row < 3; row++) {
    for (let col = 0; col < 3; col++) {
      out[3 * row + col] = p[3 * row] * q[col] + p[3 * row + 1] * q[3 + col] + p[3 * row + 2] * q[6 + col];
    }
  }
  return out;
}

/** World transforms of every node (Float64Array of 12 per node) at `values`, written into `world`. */
export function pose(model, values, world = new Float64Array(12 * model.count)) {
  const l = new Float64Array(12);
  for (let i = 0; i < model.count; i++) {
    local(model, values, i, l);
    const p = model.parent[i], o = 12 * i;
    if (p < 0) {
      world.set(l, o);
      continue;
    }
    const w = 12 * p;
    for (let row = 0; row < 3; row++) {
      const a = world[w + 3 * row], b = world[w + 3 * row + 1], c = world[w + 3 * row + 2];
      for (let col = 0; col < 3; col++) world[o + 3 * row + col] = a * l[col] + b * l[3 + col] + c * l[6 + col];
      world[o + 9 + row] = a * l[9] + b * l[10] + c * l[11] + world[w + 9 + row];
    }
  }
  return world;
}

/** The world position of node `i` in a `world` array from pose(). */
export function position(world, i) {
  return [world[12 * i + 9], world[12 * i + 10], world[12 * i + 11]];
}
