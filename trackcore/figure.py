"""Figures described in TOML (the humanoid ships in ``trackcore/data/figures``): joints of 1-DOF chains, sized by a height.

Offsets are fractions of the figure's height; a joint or effector with ``sides = true``
is written for the left side and mirrored into ``l_`` and ``r_`` copies.
"""

import math
import tomllib
from importlib.resources import files
from importlib.resources.abc import Traversable
from os import PathLike
from pathlib import Path

import numpy as np

from trackcore.errors import FormatError, HierarchyError, ParameterError
from trackcore.hierarchy import ROTATIONAL, Group, Hierarchy, Node, NodeType
from trackcore.track import is_number

HUMANOID = files("trackcore.data") / "figures" / "humanoid.toml"
_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
_MIRROR = np.array([-1.0, 1.0, 1.0])


def humanoid(height: float | None = None) -> Hierarchy:
    """The built-in humanoid, ``height`` metres tall (default 1.75)."""
    return load_figure(HUMANOID, height)


def load_figure(path: str | PathLike | Traversable, height: float | None = None) -> Hierarchy:
    """A Hierarchy from a figure TOML file, ``height`` metres tall (default: the file's); errors in the file
    name the file and the entry (FormatError), a bad ``height`` is a ParameterError."""
    if height is not None:
        height = _height(height)
    try:
        with (path if hasattr(path, "open") else Path(path)).open("rb") as handle:
            spec = tomllib.load(handle)
    except OSError as error:
        raise FormatError(error.strerror or str(error), path) from None
    except tomllib.TOMLDecodeError as error:
        raise FormatError(str(error), path) from None
    try:
        return _build(spec, height)
    except (KeyError, TypeError, ValueError, HierarchyError) as error:
        raise FormatError(f"ill-formed figure: {error}", path) from None


def _axis(text, mirrored):
    text = str(text).strip().lower()
    sign = -1.0 if text.startswith("-") else 1.0
    axis = np.array(_AXES[text.lstrip("+-")]) * sign
    if mirrored:
        axis = -axis * _MIRROR
    return tuple(axis)


def _sided(entry):
    return [("l_", False), ("r_", True)] if entry.get("sides") else [("", False)]


def _height(height, error=ParameterError):
    if not is_number(height) or not 0 < height < math.inf:
        raise error(f"height {height!r}: must be a positive finite number of metres")
    return float(height)


def _build(spec, height):
    height = _height(spec.get("height", 1.75), ValueError) if height is None else height
    sided = {e["name"] for e in spec.get("joint", []) + spec.get("effector", []) if e.get("sides")}
    nodes, groups, frame = [], [], {}

    def parent_of(entry, prefix):
        parent = entry.get("parent")
        if parent is None:
            return None
        name = prefix + parent if parent in sided else parent
        if name not in frame:
            raise KeyError(f"{entry['name']}: parent {parent!r} is not declared before it")
        return frame[name]

    for entry in spec.get("joint", []):
        for prefix, mirrored in _sided(entry):
            name = prefix + entry["name"]
            offset = np.array(entry.get("offset", (0, 0, 0)), float) * height * (_MIRROR if mirrored else 1)
            first = len(nodes)
            nodes.append(Node(name, NodeType.NEUTRAL, parent_of(entry, prefix), tuple(offset)))
            for dof in entry.get("dofs", []):
                kind = dof.get("kind", ROTATIONAL)
                limits = dof.get("limits")
                if limits is not None:
                    limits = tuple(math.radians(x) for x in limits) if kind == ROTATIONAL \
                        else tuple(x * height for x in limits)
                nodes.append(Node(f"{name}.{dof['name']}", NodeType.JOINT, nodes[-1].name,
                                  axis=_axis(dof["axis"], mirrored), kind=kind, limits=limits))
            frame[name] = nodes[-1].name
            groups.append(Group(name, list(range(first, len(nodes))), len(nodes) - 1))
    for entry in spec.get("effector", []):
        for prefix, mirrored in _sided(entry):
            offset = np.array(entry.get("offset", (0, 0, 0)), float) * height * (_MIRROR if mirrored else 1)
            nodes.append(Node(prefix + entry["name"], NodeType.NEUTRAL, parent_of(entry, prefix), tuple(offset)))
    return Hierarchy(nodes, _depth_first(groups, nodes), name=spec.get("name", "figure"),
                     units=spec.get("units", ""), meta={"height": height})


def _depth_first(groups, nodes):
    """Groups in depth-first order, as a BVH file lists its joints."""
    children = {}
    for node in nodes:
        children.setdefault(node.parent, []).append(node.name)
    order, stack = {}, [None]
    while stack:
        name = stack.pop()
        if name is not None:
            order[name] = len(order)
        stack.extend(reversed(children.get(name, [])))
    return sorted(groups, key=lambda g: order[nodes[g.nodes[0]].name])
