"""Whether two motions are of one figure, and renaming a figure's joints by a joint-name map.

Two figures are the same for concatenating, blending or comparing when they have the same
joints in the same order under the same parents, and each joint the same DOFs (names,
kinds, axes) in the same order. Offsets may differ (two performers of one rig). A map
``{name in B: name in A}`` renames B's joints first, with their DOFs (``<joint>.<dof>``),
tracks and sites.
"""

import numpy as np

from trackcore.errors import HierarchyError, ParameterError
from trackcore.hierarchy import Hierarchy, NodeType
from trackcore.params import read_values
from trackcore.sequence import Motion, Sequence


def joints(hierarchy):
    """One entry per joint, in order: (name, parent joint, ((dof, kind, axis), ...))."""
    owner = {}
    for group in hierarchy.groups:
        for i in group.nodes:
            owner[i] = group.name
    out = []
    for group in hierarchy.groups:
        parent = hierarchy.parent[group.nodes[0]]
        dofs = tuple((hierarchy.nodes[i].name, "translation" if hierarchy.translational[i] else "rotation",
                      "".join(_axis_name(hierarchy.axis[i])))
                     for i in group.nodes if hierarchy.type[i] == NodeType.JOINT)
        out.append((group.name, owner.get(int(parent)) if parent >= 0 else None, dofs))
    return out


def _axis_name(axis):
    k = int(np.argmax(np.abs(axis)))
    if np.isclose(abs(axis[k]), 1.0):
        return ("-" if axis[k] < 0 else "") + "xyz"[k]
    return ",".join(f"{x:.6g}" for x in axis)


def first_difference(a, b, labels=("A", "B")):
    """The first way figure ``b`` differs from figure ``a``, as a sentence (None when they are the same)."""
    first, second = joints(a), joints(b)
    for k, (x, y) in enumerate(zip(first, second)):
        if x[0] != y[0]:
            return f"joint {k + 1} is {x[0]!r} in {labels[0]} but {y[0]!r} in {labels[1]}"
        if x[1] != y[1]:
            return f"joint {x[0]!r} hangs from {x[1]!r} in {labels[0]} but from {y[1]!r} in {labels[1]}"
        if x[2] != y[2]:
            return _dof_difference(x[0], x[2], y[2], labels)
    if len(first) != len(second):
        longer, label = (first, labels[0]) if len(first) > len(second) else (second, labels[1])
        return (f"{labels[0]} has {len(first)} joints and {labels[1]} {len(second)}: "
                f"{longer[min(len(first), len(second))][0]!r} is only in {label}")
    return None


def _dof_difference(joint, first, second, labels):
    for k, (x, y) in enumerate(zip(first, second)):
        if x != y:
            return (f"DOF {k + 1} of joint {joint!r} is {_dof(x)} in {labels[0]} but {_dof(y)} in {labels[1]}")
    return f"joint {joint!r} has {len(first)} DOFs in {labels[0]} but {len(second)} in {labels[1]}"


def _dof(dof):
    name, kind, axis = dof
    return f"{name} ({kind} {'along' if kind == 'translation' else 'about'} {axis})"


def read_joint_map(path):
    """A joint-name map from a TOML or JSON file: its ``[joints]`` table of ``name_in_B = "name_in_A"``."""
    table = read_values(path, "joints")
    if not table:
        raise ParameterError(f"{path}: no [joints] table (name_in_second = \"name_in_first\")")
    for key, value in table.items():
        if not isinstance(value, str) or not value:
            raise ParameterError(f"{path}: [joints] {key!r} must name a joint (a string), not {value!r}")
    targets = list(table.values())
    twice = sorted({t for t in targets if targets.count(t) > 1})
    if twice:
        raise ParameterError(f"{path}: [joints] maps several joints onto {', '.join(map(repr, twice))}")
    return dict(table)


def check_joints(mapping, joints, figure):
    """A ParameterError naming the joints ``mapping`` renames that figure ``figure`` (its ``joints``) has not."""
    unknown = sorted(set(mapping) - set(joints))
    if unknown:
        raise ParameterError(f"joint map: {figure!r} has no joint {', '.join(map(repr, unknown))}")


def renamer(mapping):
    """The function renaming a joint, or a node or DOF ``<joint>.<name>`` of it, by ``mapping``."""
    longest_first = sorted(mapping.items(), key=lambda item: -len(item[0]))

    def new_name(name):
        for old, new in longest_first:
            if name == old:
                return new
            if name.startswith(old + "."):
                return new + name[len(old):]
        return name

    return new_name


def renamed(motion, mapping):
    """``motion`` with its joints renamed by ``mapping`` (and their nodes ``<joint>.*``, DOFs, tracks)."""
    h = motion.hierarchy
    check_joints(mapping, h.joint_names, h.name)
    new_name = renamer(mapping)
    nodes = [n.replace(name=new_name(n.name), parent=None if n.parent is None else new_name(n.parent))
             for n in h.nodes]
    groups = [g.replace(name=new_name(g.name)) for g in h.groups]
    try:
        hierarchy = Hierarchy(nodes, groups, dofs=[new_name(d) for d in h.dofs], name=h.name, units=h.units,
                              meta=h.meta)
    except HierarchyError as error:
        raise ParameterError(f"joint map: {error}") from None
    seq = motion.sequence
    sequence = Sequence(seq.times, {new_name(n): ch for n, ch in seq.channels.items()}, seq.rate, seq.meta)
    return Motion(hierarchy, sequence, motion.source, dict(motion.meta))


def require_same_figure(first, second, labels, mapping=None):
    """``second`` (renamed by ``mapping`` if given) when it is of ``first``'s figure; else an error naming
    the first difference."""
    if mapping:
        second = renamed(second, mapping)
    difference = first_difference(first.hierarchy, second.hierarchy, labels)
    if difference:
        hint = "" if mapping else " (a --map FILE can rename joints: [joints] name_in_second = \"name_in_first\")"
        raise ParameterError(f"not the same figure: {difference}{hint}")
    return second
