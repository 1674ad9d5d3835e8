"""Mirroring a motion through a plane: left and right swap, the world positions reflect.

Joints pair by name (:func:`partner`, or a map given by the user); a joint without a
partner is its own (a spine joint). The reflection M flips one world axis (x, the
figure's left, by default). The mirrored figure takes each node's rest offset from its
partner's, reflected, so its joints land exactly where the original's partners do,
reflected; each DOF takes its partner's track, negated where the two axes demand it.
A rotation by v about axis a reflects to the rotation by v about -M a; a translation by v
along a to the translation by v along M a. So a DOF on axis b takes ``s v`` with s = b . (-M a)
(rotation) or s = b . (M a) (translation), which must be +1 or -1.

Name rule, first match wins, and only when the partner name exists in the figure:
``Left``/``Right`` anywhere (any case: LeftArm, mixamorig:LeftHand, left_knee); then a side
letter standing as a word at either end, ``L``/``R`` or ``l``/``r``, before an uppercase
letter or a separator (LThumb, l_hip, L.Hand) or after a separator (hand.L, foot_r).
"""

import os
import re
from collections.abc import Collection, Mapping

import numpy as np

from trackcore.edit import all_keys, assemble, keys_of
from trackcore.errors import EditError, HierarchyError
from trackcore.hierarchy import Hierarchy, NodeType
from trackcore.params import read_values
from trackcore.sequence import Motion

AXES = {"x": 0, "y": 1, "z": 2}
_WORD = re.compile(r"left|right", re.I)
_SIDES = {"left": "right", "right": "left", "l": "r", "r": "l"}
_LEADING = re.compile(r"^([LRlr])(?=[A-Z]|[_.:\- ])")
_TRAILING = re.compile(r"(?<=[_.:\- ])([LRlr])$")


def _swap_case(word):
    other = _SIDES[word.lower()]
    if word.isupper():
        return other.upper()
    return other.capitalize() if word[0].isupper() else other


def candidates(name: str) -> list[str]:
    """Names the rule could pair ``name`` with, in the order the rule tries them."""
    found = []
    word = _WORD.search(name)
    if word:
        found.append(name[:word.start()] + _swap_case(word.group()) + name[word.end():])
    for pattern in (_LEADING, _TRAILING):
        letter = pattern.search(name)
        if letter:
            found.append(name[:letter.start()] + _swap_case(letter.group()) + name[letter.end():])
    return found


def partner(name: str, names: Collection[str]) -> str:
    """The name ``name`` pairs with among ``names`` by the rule (itself when none matches)."""
    for candidate in candidates(name):
        if candidate != name and candidate in names:
            return candidate
    return name


def read_map(path: str | os.PathLike) -> dict[str, str]:
    """Pairs from a TOML or JSON file: ``[pairs]`` of ``left = "right"``; both directions apply."""
    table = read_values(path, "pairs")
    pairs = {}
    for a, b in table.items():
        if not isinstance(b, str):
            raise EditError(f"{path}: [pairs] {a} must name a joint (a string), not {b!r}")
        for one, other in ((a, b), (b, a)):
            if pairs.get(one, other) != other:
                raise EditError(f"{path}: {one!r} is paired twice ({pairs[one]!r} and {other!r})")
            pairs[one] = other
    return pairs


def joint_pairs(hierarchy: Hierarchy, pairs: Mapping[str, str] | None = None) -> dict[str, str]:
    """Each joint's partner by name: the map's pairs first, then the rule."""
    names = set(hierarchy.joint_names)
    given = dict(pairs or {})
    unknown = sorted(n for n in given if n not in names)
    if unknown:
        raise EditError(f"mirror map: no joint named {', '.join(map(repr, unknown))} in {hierarchy.name!r}")
    out = {name: given.get(name) or partner(name, names) for name in hierarchy.joint_names}
    for name, other in out.items():
        if out[other] != name:
            raise EditError(f"mirror: {name!r} pairs with {other!r}, but {other!r} pairs with {out[other]!r}")
    return out


def _node_partners(hierarchy, joints):
    """Each node's partner: nodes of a joint map to the same place in the partner joint;
    other nodes (end sites, effectors) by ``<joint>.rest`` names or by the rule."""
    out = {}
    for group in hierarchy.groups:
        other = hierarchy.group(joints[group.name])
        if len(other.nodes) != len(group.nodes):
            raise EditError(f"mirror: {group.name!r} and {other.name!r} have different DOF chains")
        out.update({hierarchy.nodes[a].name: hierarchy.nodes[b].name for a, b in zip(group.nodes, other.nodes)})
    names = {node.name for node in hierarchy.nodes}
    for node in hierarchy.nodes:
        if node.name in out:
            continue
        owners = [j for j in joints if node.name.startswith(f"{j}.")]
        owner = max(owners, key=len) if owners else None
        renamed = None if owner is None else joints[owner] + node.name[len(owner):]
        out[node.name] = renamed if renamed in names else partner(node.name, names)
    return out


def mirror(motion: Motion, axis: str = "x", pairs: Mapping[str, str] | None = None) -> Motion:
    """A new Motion: ``motion`` reflected through the plane normal to ``axis``, left and right swapped."""
    if axis not in AXES:
        raise EditError(f"mirror: axis must be x, y or z, not {axis!r}")
    h = motion.hierarchy
    flip = np.ones(3)
    flip[AXES[axis]] = -1.0
    joints = joint_pairs(h, pairs)
    nodes_of = _node_partners(h, joints)
    signs = {}
    nodes = []
    for node in h.nodes:
        source = h.node(nodes_of[node.name])
        if source.type != node.type or (node.type == NodeType.JOINT and source.kind != node.kind):
            raise EditError(f"mirror: {node.name!r} and {source.name!r} are different kinds of node")
        if (node.parent is None) != (source.parent is None) or \
                (node.parent is not None and nodes_of[source.parent] != node.parent):
            raise EditError(f"mirror: {node.name!r} and {source.name!r} hang from joints that do not pair")
        limits = None
        if node.type == NodeType.JOINT:
            signs[node.name] = _sign(node, source, flip)
            if source.limits is not None:
                limits = tuple(sorted(signs[node.name] * np.asarray(source.limits, float)))
        nodes.append(_reflected(node, source, flip, limits))
    groups = [g.replace(meta=_group_meta(g, h.group(joints[g.name]), flip)) for g in h.groups]
    try:
        mirrored = Hierarchy(nodes, groups, dofs=h.dofs, name=h.name, units=h.units, meta=h.meta)
    except HierarchyError as error:
        raise EditError(f"mirror: {error}") from None
    return Motion(mirrored, _mirrored_sequence(motion.sequence, h, nodes_of, signs), motion.source, dict(motion.meta))


def _sign(node, source, flip):
    image = flip * np.asarray(source.axis, float)
    if node.kind != "translational":
        image = -image
    axis = np.asarray(node.axis, float)
    sign = float(np.dot(axis, image) / (np.linalg.norm(axis) * np.linalg.norm(image)))
    if not np.isclose(abs(sign), 1.0, atol=1e-9):
        raise EditError(f"mirror: the axis of {node.name!r} is not the mirror image of {source.name!r}'s")
    return float(np.sign(sign))


def _reflected(node, source, flip, limits):
    """``node`` with the reflected rest offset (and transform, mesh) of its partner ``source``, and ``limits``."""
    reflect = np.diag(np.r_[flip, 1.0])
    transform = mesh = None
    if source.transform is not None:
        transform = reflect @ source.transform @ reflect
    if source.mesh is not None:
        mesh = dict(source.mesh, vertices=source.mesh["vertices"] * flip, faces=source.mesh["faces"][:, ::-1])
    return node.replace(offset=flip * np.asarray(source.offset), limits=limits, transform=transform, mesh=mesh,
                        camera=source.camera)


def _group_meta(group, source, flip):
    meta = dict(group.meta)
    if "offset" in source.meta:
        meta["offset"] = [float(x) for x in flip * np.asarray(source.meta["offset"], float)]
    return meta


def _mirrored_sequence(sequence, hierarchy, nodes_of, signs):
    """Each DOF's track from its partner's, times the sign; scalar tracks as they are."""
    tracks = {name: keys for name, keys in all_keys(sequence).items() if name not in signs}
    for dof in hierarchy.dofs:
        source = nodes_of[dof]
        if source in sequence.channels:
            keys = keys_of(sequence, source)
            keys.values, keys.slopes = keys.values * signs[dof], keys.slopes * signs[dof]
            tracks[dof] = keys
    return assemble(sequence, tracks)
