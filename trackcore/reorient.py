"""A motion in another program's conventions: lengths scaled, the world turned from Y up to Z up.

Scaling multiplies every length: offsets, translational DOFs (values, slopes, limits), meshes
and FREE transforms. Z up turns the world by +90 degrees about X, as Blender's importer does:
(x, y, z) becomes (x, -z, y). Every offset, axis, transform and mesh is turned, so each
joint's world position is the turned one. A joint named by its channels (BVH's
``Yrotation``) keeps channels on X, Y or Z: a DOF whose axis turns onto -Z becomes a
``Zrotation`` with its values negated, so the file stays a plain BVH.
"""

import numpy as np

from trackcore.edit import all_keys, assemble
from trackcore.errors import ParameterError
from trackcore.hierarchy import Hierarchy, NodeType
from trackcore.sequence import Motion

UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def reoriented(motion: Motion, up: str = "y", scale: float = 1.0) -> Motion:
    """A new Motion with lengths times ``scale`` and, for ``up="z"``, the world turned to Z up."""
    if up not in ("y", "z"):
        raise ParameterError(f"--up must be y or z, not {up!r}")
    if not (np.isfinite(scale) and scale > 0):
        raise ParameterError(f"--scale must be a positive number, not {scale!r}")
    if up == "y" and scale == 1.0:
        return motion
    turn = Z_UP if up == "z" else np.eye(3)
    h = motion.hierarchy
    renamed, signs = _channel_names(h, turn)
    nodes = [_node(node, turn, scale, renamed, signs) for node in h.nodes]
    groups = [g.replace(meta=_group_meta(g, h, turn, scale, renamed)) for g in h.groups]
    meta = {**h.meta, "up": up} if up == "z" else dict(h.meta)
    hierarchy = Hierarchy(nodes, groups, dofs=[renamed.get(d, d) for d in h.dofs], name=h.name,
                          units=_units(h.units, scale), meta=meta)
    tracks = {}
    for name, keys in all_keys(motion.sequence).items():
        factor = signs.get(name, 1.0)
        if name in h.dof_position and not h.is_rotational(name):
            factor *= scale
        keys.values, keys.slopes = keys.values * factor, keys.slopes * factor
        tracks[renamed.get(name, name)] = keys
    return motion.replace(hierarchy=hierarchy, sequence=assemble(motion.sequence, tracks), meta=dict(motion.meta))


def _channel_names(h, turn):
    """New names and signs of the DOFs of joints named by channels, whose turned axes fall on X, Y or Z."""
    renamed, signs = {}, {}
    for group in h.groups:
        if "channels" not in group.meta:
            continue
        for i in group.nodes:
            if h.type[i] != NodeType.JOINT:
                continue
            name = h.nodes[i].name
            axis = turn @ h.axis[i]
            k = int(np.argmax(np.abs(axis)))
            kind = "position" if h.translational[i] else "rotation"
            renamed[name] = f"{group.name}.{'XYZ'[k]}{kind}"
            signs[name] = float(np.sign(axis[k]))
    return renamed, signs


def _node(node, turn, scale, renamed, signs):
    changes = {"name": renamed.get(node.name, node.name), "parent": renamed.get(node.parent, node.parent),
               "offset": turn @ np.asarray(node.offset) * scale}
    if node.type == NodeType.JOINT:
        sign = signs.get(node.name, 1.0)  # a renamed DOF's axis lands on +X, +Y or +Z, its values negated
        changes["axis"] = turn @ np.asarray(node.axis) * sign
        if node.limits is not None:
            factor = sign * (scale if node.kind == "translational" else 1.0)
            changes["limits"] = tuple(sorted(x * factor for x in node.limits))
    if node.transform is not None:
        transform = np.array(node.transform)
        transform[:3, :3] = turn @ transform[:3, :3] @ turn.T
        transform[:3, 3] = turn @ transform[:3, 3] * scale
        changes["transform"] = transform
    if node.mesh is not None:
        changes["mesh"] = dict(node.mesh, vertices=node.mesh["vertices"] @ turn.T * scale)
    return node.replace(**changes)


def _group_meta(group, h, turn, scale, renamed):
    meta = dict(group.meta)
    if "offset" in meta:
        meta["offset"] = [float(x) for x in turn @ np.asarray(meta["offset"], float) * scale]
    if "channels" in meta:
        meta["channels"] = [renamed[f"{group.name}.{c}"].rpartition(".")[2] for c in meta["channels"]]
    return meta


def _units(units, scale):
    """The unit after scaling: a known unit that scales onto another known one, otherwise undeclared."""
    if scale == 1.0:
        return units
    if units in UNITS:
        size = UNITS[units] / scale
        for name, metres in UNITS.items():
            if np.isclose(size, metres, rtol=1e-9):
                return name
    return ""
