"""The node_3D tree of a figure, compiled to flat arrays in topological order.

Node types follow the TRACK paper: NEUTRAL (a fixed offset), JOINT (one degree of
freedom, rotational about or translational along a unit axis of its own frame),
FREE (an arbitrary rigid transform), FIGURE (a triangle mesh bound to its parent) and
CAMERA (a projection). Every JOINT is one DOF, named like the track that drives it.

A *group* gathers the nodes of one multi-DOF joint (a BVH joint, an anatomical joint):
a NEUTRAL carrying the offset followed by its chain of JOINTs. Its ``frame`` node (the
chain's last node) gives the joint's position and orientation to its children.
"""

import functools
import hashlib
import json
import operator
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from enum import IntEnum
from types import MappingProxyType

import numpy as np

from trackcore.errors import EditError, HierarchyError
from trackcore.metadata import FrozenDict, FrozenList, frozen_map
from trackcore.rotations import cardinal_axes


class NodeType(IntEnum):
    NEUTRAL = 0
    JOINT = 1
    FREE = 2
    FIGURE = 3
    CAMERA = 4


ROTATIONAL = "rotational"
TRANSLATIONAL = "translational"


@dataclass(frozen=True, eq=False)
class Node:
    """One node_3D; ``parent`` is a node name (None for a top-level node).

    A Node never changes: it keeps its numbers as tuples of floats and read-only copies of
    the arrays it is given (``transform``, the ``mesh`` arrays); :meth:`replace` makes a new one.
    """

    name: str
    type: NodeType = NodeType.NEUTRAL
    parent: str | None = None
    offset: tuple = (0.0, 0.0, 0.0)
    axis: tuple = (0.0, 0.0, 0.0)
    kind: str | None = None  # JOINT: ROTATIONAL or TRANSLATIONAL
    limits: tuple | None = None  # JOINT: (low, high) in radians or length units
    transform: np.ndarray | None = None  # FREE: rest transform (4x4) after the offset
    mesh: Mapping | None = None  # FIGURE: {"vertices": (V,3), "faces": (T,3), "weights": optional}
    camera: Mapping | None = None  # CAMERA: {"projection": "perspective"|"parallel", ...}

    def __post_init__(self):
        keep = functools.partial(object.__setattr__, self)
        if not isinstance(self.name, str) or not self.name:
            raise HierarchyError(f"a node's name must be a non-empty string, not {self.name!r}")
        if type(self.type) is not NodeType:
            try:
                keep("type", NodeType(self.type))
            except ValueError:
                raise HierarchyError(f"node {self.name!r}: no node type {self.type!r}") from None
        keep("offset", _numbers(self.offset, 3, self.name, "offset"))
        keep("axis", _numbers(self.axis, 3, self.name, "axis"))
        if self.limits is not None:
            keep("limits", _numbers(self.limits, 2, self.name, "limits"))
        if self.transform is not None:
            keep("transform", _read_only(self.transform, float))
        for part, value in (("mesh", self.mesh), ("camera", self.camera)):
            if value is not None and not isinstance(value, Mapping):
                raise HierarchyError(f"node {self.name!r}: {part} must be a map, not a {type(value).__name__}")
        if self.mesh is not None:
            keep("mesh", FrozenDict({key: _read_only(value) for key, value in self.mesh.items()}))
        if self.camera is not None:
            keep("camera", frozen_map(dict(self.camera), f"CAMERA {self.name!r}"))

    def replace(self, **changes) -> "Node":
        """A new Node with some fields replaced (``offset=...``, ``limits=...``)."""
        return replace(self, **changes)


@dataclass(frozen=True, eq=False)
class Group:
    """The nodes of one joint as a person names it; ``frame`` is the index of its last node."""

    name: str
    nodes: tuple
    frame: int
    meta: Mapping = field(default_factory=FrozenDict)

    def __post_init__(self):
        try:
            object.__setattr__(self, "nodes", tuple(map(operator.index, self.nodes)))
            object.__setattr__(self, "frame", operator.index(self.frame))
        except TypeError:
            raise HierarchyError(f"group {self.name!r}: its nodes and frame are node indices (whole numbers)") \
                from None
        object.__setattr__(self, "meta", frozen_map(self.meta, f"group {self.name!r} meta"))

    def replace(self, **changes) -> "Group":
        """A new Group with some fields replaced (``meta=...``)."""
        return replace(self, **changes)


def _numbers(values, count, name, what):
    """``values`` as a tuple of ``count`` floats, or a HierarchyError naming the node."""
    try:
        numbers = tuple(map(float, values))
    except (TypeError, ValueError):
        numbers = ()
    if len(numbers) != count:
        raise HierarchyError(f"node {name!r}: {what} must be {count} numbers, not {values!r}")
    return numbers


def _read_only(array, dtype=None):
    out = np.array(array, dtype=dtype)
    out.flags.writeable = False
    return out


def _units(joints):
    """The unit axes (J, 3) of JOINT nodes, or a HierarchyError naming the first whose axis is zero or
    not finite."""
    axes = np.array([nd.axis for nd in joints], dtype=float).reshape(len(joints), 3)
    norms = np.sqrt(np.einsum("ij,ij->i", axes, axes))
    bad = ~np.isfinite(norms) | (norms == 0)
    if bad.any():
        nd = joints[int(np.argmax(bad))]
        raise HierarchyError(f"joint {nd.name!r}: axis {list(nd.axis)} is not a non-zero 3-vector")
    return axes / norms[:, None]


class Hierarchy:
    """A figure's node tree, with its arrays (``parent``, ``type``, ``axis``, ``offset``...).

    A Hierarchy never changes: its nodes and groups are frozen, its lists and arrays are
    read-only and its attributes refuse to be set. Nodes are kept in topological order (a
    parent before its children). ``dofs`` lists the JOINT names in value order: the column
    order of every values array. Compiled once:
    ``dof_position`` (DOF name -> column), ``rotational`` (D,) (which columns are angles),
    ``rest_pose`` (D,) (every DOF at 0, the pose of the rest matrices: what a DOF without a
    track holds) and, per node, whether its axis is a signed x, y or z (``cardinal``,
    ``axis_index``, ``axis_sign``).
    """

    def __init__(self, nodes: Iterable[Node], groups: Iterable[Group] = (), dofs: Iterable[str] | None = None,
                 name: str = "figure", units: str = "", meta: Mapping | None = None):
        self.name = name
        self.units = units
        self.meta = frozen_map(meta, "hierarchy meta")
        self.nodes = FrozenList(nodes)
        self._index = {}
        for i, node in enumerate(self.nodes):
            if not isinstance(node, Node):
                raise HierarchyError(f"node {i}: a {type(node).__name__} is not a Node")
            if node.name in self._index:
                raise HierarchyError(f"duplicate node name {node.name!r}")
            if node.parent is not None and node.parent not in self._index:
                raise HierarchyError(
                    f"node {node.name!r}: parent {node.parent!r} is not an earlier node")
            self._index[node.name] = i
        joints = [n.name for n in self.nodes if n.type == NodeType.JOINT]
        self.dofs = FrozenList(joints if dofs is None else dofs)
        if sorted(self.dofs) != sorted(joints):
            raise HierarchyError("dofs must name every JOINT node exactly once")
        self.groups = FrozenList(groups)
        self._group_index = {}
        for group in self.groups:
            _check_group(group, len(self.nodes), self._group_index)
            self._group_index[group.name] = group
        self._compile()
        for array in (self.parent, self.type, self.offset, self.axis, self.translational, self.dof_of_node,
                      self.rest, self.limits, self.node_of_dof, self.rotational, self.rest_pose, self.cardinal,
                      self.axis_index, self.axis_sign, self.depth):
            array.flags.writeable = False
        self._index, self._group_index = MappingProxyType(self._index), MappingProxyType(self._group_index)
        self._sealed = True

    def __setattr__(self, name, value):
        if self.__dict__.get("_sealed"):
            raise AttributeError(f"a Hierarchy is read-only (cannot set {name!r}): build a new one")
        super().__setattr__(name, value)

    def __delattr__(self, name):
        raise AttributeError(f"a Hierarchy is read-only (cannot delete {name!r}): build a new one")

    def __reduce__(self):
        return Hierarchy, (list(self.nodes), list(self.groups), list(self.dofs), self.name, self.units,
                           dict(self.meta))

    def _compile(self):
        n = len(self.nodes)
        self.parent = np.array([-1 if nd.parent is None else self._index[nd.parent]
                                for nd in self.nodes], dtype=np.int64)
        self.type = np.array([int(nd.type) for nd in self.nodes], dtype=np.int8)
        self.offset = np.array([nd.offset for nd in self.nodes], dtype=float).reshape(n, 3)
        self.axis = np.zeros((n, 3))
        self.translational = np.zeros(n, dtype=bool)
        self.dof_of_node = np.full(n, -1, dtype=np.int64)
        self.rest = np.tile(np.eye(4), (n, 1, 1))
        self.rest[:, :3, 3] = self.offset
        dof_position = {name: i for i, name in enumerate(self.dofs)}
        self.limits = np.tile([-np.inf, np.inf], (len(self.dofs), 1))
        joints = [i for i, nd in enumerate(self.nodes) if nd.type == NodeType.JOINT]
        for i in joints:
            nd = self.nodes[i]
            if nd.kind not in (ROTATIONAL, TRANSLATIONAL):
                raise HierarchyError(f"joint {nd.name!r}: kind must be rotational or translational")
            if nd.limits is not None:
                low, high = nd.limits
                if not low <= high:
                    raise HierarchyError(f"joint {nd.name!r}: limits {nd.limits} are reversed")
                self.limits[dof_position[nd.name]] = (low, high)
        self.axis[joints] = _units([self.nodes[i] for i in joints])
        self.translational[joints] = [self.nodes[i].kind == TRANSLATIONAL for i in joints]
        self.dof_of_node[joints] = [dof_position[self.nodes[i].name] for i in joints]
        for i, nd in enumerate(self.nodes):
            if nd.type == NodeType.FREE and nd.transform is not None:
                self.rest[i] = self.rest[i] @ _rigid(nd.transform, nd.name)
            elif nd.type == NodeType.FIGURE:
                _check_mesh(nd)
            elif nd.type == NodeType.CAMERA:
                projection_matrix(nd.camera or {}, nd.name)
        self.node_of_dof = np.empty(len(self.dofs), dtype=np.int64)
        self.node_of_dof[self.dof_of_node[self.dof_of_node >= 0]] = np.nonzero(self.dof_of_node >= 0)[0]
        self.dof_position = MappingProxyType(dof_position)
        self.rotational = ~self.translational[self.node_of_dof]
        self.rest_pose = np.zeros(len(self.dofs))
        self.cardinal, self.axis_index, self.axis_sign = cardinal_axes(self.axis)
        depth, children = [0] * n, [[] for _ in range(n)]
        for i, p in enumerate(self.parent.tolist()):  # a parent comes before its children
            if p >= 0:
                depth[i] = depth[p] + 1
                children[p].append(i)
        self.depth = np.array(depth, dtype=np.int64)
        self.children = FrozenList(tuple(c) for c in children)

    # -- lookup -------------------------------------------------------------------
    def __len__(self):
        return len(self.nodes)

    def index(self, name: str | int) -> int:
        """The array index of a node, by name or index."""
        if isinstance(name, (int, np.integer)):
            if not 0 <= name < len(self.nodes):
                raise HierarchyError(f"no node at index {name}")
            return int(name)
        try:
            return self._index[name]
        except KeyError:
            raise HierarchyError(f"{self.name}: no node named {name!r}") from None

    def node(self, name: str | int) -> Node:
        return self.nodes[self.index(name)]

    def dof_index(self, names: Iterable[str]) -> np.ndarray:
        """Column indices of DOF names."""
        missing = [n for n in names if n not in self.dof_position]
        if missing:
            raise HierarchyError(f"{self.name}: unknown DOF(s) {', '.join(missing)}")
        return np.array([self.dof_position[n] for n in names], dtype=np.int64)

    def is_rotational(self, name: str) -> bool:
        """Whether ``name`` is a rotational DOF (an angle); False for a translation or a name that is no DOF."""
        column = self.dof_position.get(name)
        return column is not None and bool(self.rotational[column])

    def group(self, name: str) -> Group:
        try:
            return self._group_index[name]
        except KeyError:
            raise HierarchyError(f"{self.name}: no joint named {name!r}") from None

    @property
    def joint_names(self) -> list[str]:
        """Names of the groups (joints as a person names them), in order."""
        return [g.name for g in self.groups]

    @property
    def joint_frames(self) -> np.ndarray:
        """Node index giving each group's position, in group order."""
        return np.array([g.frame for g in self.groups], dtype=np.int64)

    def chain(self, root: str | int, end: str | int) -> list[int]:
        """Node indices from ``root`` down to ``end`` (both included); raises if not an ancestor."""
        root, end = self.index(root), self.index(end)
        path = [end]
        while path[-1] != root:
            parent = self.parent[path[-1]]
            if parent < 0:
                raise HierarchyError(f"{self.nodes[root].name!r} is not an ancestor of {self.nodes[end].name!r}")
            path.append(int(parent))
        return path[::-1]

    def chain_dofs(self, root: str | int, end: str | int) -> np.ndarray:
        """Columns of the DOFs on the chain from ``root`` to ``end``."""
        return np.array([self.dof_of_node[i] for i in self.chain(root, end) if self.dof_of_node[i] >= 0],
                        dtype=np.int64)

    # -- serialization ----------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain data (lists, floats, strings) for files and bus messages."""
        nodes = []
        type_names = {t: t.name for t in NodeType}
        for nd in self.nodes:  # a Node's numbers are tuples of floats already
            item = {"name": nd.name, "type": type_names[nd.type], "parent": nd.parent, "offset": list(nd.offset)}
            if nd.type is NodeType.JOINT:
                item.update(axis=list(nd.axis), kind=nd.kind, limits=None if nd.limits is None else list(nd.limits))
            if nd.transform is not None:
                item["transform"] = np.asarray(nd.transform, float).tolist()
            if nd.mesh is not None:
                item["mesh"] = {k: np.asarray(v).tolist() for k, v in nd.mesh.items()}
            if nd.camera is not None:
                item["camera"] = dict(nd.camera)
            nodes.append(item)
        return {"name": self.name, "units": self.units, "dofs": list(self.dofs), "nodes": nodes,
                "groups": [{"name": g.name, "nodes": list(map(int, g.nodes)), "frame": int(g.frame),
                            "meta": g.meta} for g in self.groups],
                "meta": self.meta}

    @classmethod
    def from_dict(cls, data: Mapping) -> "Hierarchy":
        """Inverse of :meth:`to_dict`; raises HierarchyError on ill-formed data."""
        try:
            nodes = []
            for item in data["nodes"]:
                mesh = item.get("mesh")
                nodes.append(Node(
                    name=str(item["name"]), type=NodeType[item["type"]], parent=item.get("parent"),
                    offset=tuple(float(x) for x in item.get("offset", (0, 0, 0))),
                    axis=tuple(float(x) for x in item.get("axis", (0, 0, 0))),
                    kind=item.get("kind"),
                    limits=None if item.get("limits") is None else tuple(item["limits"]),
                    transform=None if item.get("transform") is None else np.array(item["transform"], float),
                    mesh=None if mesh is None else {k: np.asarray(v) for k, v in mesh.items()},
                    camera=item.get("camera")))
            groups = [Group(str(g["name"]), g["nodes"], g["frame"], g.get("meta")) for g in data.get("groups", ())]
            return cls(nodes, groups, dofs=data.get("dofs"), name=data.get("name", "figure"),
                       units=data.get("units", ""), meta=data.get("meta"))
        except HierarchyError:
            raise
        except EditError as error:  # metadata that is not plain data: here, ill-formed hierarchy data
            raise HierarchyError(f"ill-formed hierarchy data: {error}") from None
        except (KeyError, TypeError, ValueError, AttributeError, OverflowError) as error:
            raise HierarchyError(f"ill-formed hierarchy data: {type(error).__name__}: {error}") from None

    def layout(self) -> str:
        """A short stable hash of the DOFs and the hierarchy (the bus's ``layout`` field)."""
        text = json.dumps({"dofs": self.dofs, "nodes": self.to_dict()["nodes"]}, sort_keys=True)
        return hashlib.sha1(text.encode()).hexdigest()[:16]


def _check_group(group, count, earlier):
    """A group names its joint once and holds node indices inside a hierarchy of ``count`` nodes, its frame
    among them."""
    if not isinstance(group, Group):
        raise HierarchyError(f"a {type(group).__name__} is not a Group")
    if group.name in earlier:
        raise HierarchyError(f"duplicate group name {group.name!r}")
    if not group.nodes or group.frame not in group.nodes or not all(0 <= i < count for i in group.nodes):
        raise HierarchyError(f"group {group.name!r}: node indices outside the hierarchy")


def _rigid(transform, name):
    matrix = np.asarray(transform, dtype=float)
    if matrix.shape != (4, 4) or not np.allclose(matrix[:3, :3] @ matrix[:3, :3].T, np.eye(3), atol=1e-6) \
            or not np.allclose(matrix[3], [0, 0, 0, 1]):
        raise HierarchyError(f"FREE node {name!r}: transform must be a rigid 4x4 matrix")
    return matrix


def _check_mesh(node):
    """A FIGURE holds a triangle mesh in its parent joint's frame: vertices (V, 3), faces (T, 3)."""
    mesh = node.mesh or {}
    vertices = np.asarray(mesh.get("vertices", np.zeros((0, 3))), dtype=float)
    faces = np.asarray(mesh.get("faces", np.zeros((0, 3))))
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise HierarchyError(f"FIGURE {node.name!r}: mesh needs vertices (V, 3) and triangle faces (T, 3)")
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise HierarchyError(f"FIGURE {node.name!r}: a face names a vertex that does not exist")
    if node.parent is None:
        raise HierarchyError(f"FIGURE {node.name!r}: a mesh is bound to a parent joint")


def projection_matrix(camera, name="camera", aspect=1.0):
    """The 4x4 projection of a CAMERA: ``perspective`` (vertical ``fov`` degrees) or ``parallel``
    (vertical ``height`` of the view), looking down its own -z between ``near`` and ``far``."""
    kind = camera.get("projection", "perspective")
    near, far = float(camera.get("near", 0.1)), float(camera.get("far", 100.0))
    if not 0 < near < far:
        raise HierarchyError(f"CAMERA {name!r}: needs 0 < near < far")
    depth = np.array([-(far + near) / (far - near), -2 * far * near / (far - near)])
    out = np.zeros((4, 4))
    if kind == "perspective":
        fov = float(camera.get("fov", 45.0))
        if not 0 < fov < 180:
            raise HierarchyError(f"CAMERA {name!r}: fov must be between 0 and 180 degrees")
        focal = 1.0 / np.tan(np.radians(fov) / 2)
        out[0, 0], out[1, 1] = focal / aspect, focal
        out[2, 2:], out[3, 2] = depth, -1.0
    elif kind == "parallel":
        height = float(camera.get("height", 2.0))
        if not height > 0:
            raise HierarchyError(f"CAMERA {name!r}: the view height must be positive")
        out[0, 0], out[1, 1] = 2.0 / (height * aspect), 2.0 / height
        out[2, 2], out[2, 3], out[3, 3] = -2.0 / (far - near), -(far + near) / (far - near), 1.0
    else:
        raise HierarchyError(f"CAMERA {name!r}: projection must be perspective or parallel, not {kind!r}")
    return out


def rigid_inverse(matrix):
    """Inverse of rigid transforms (..., 4, 4): transpose the rotation, rotate back the translation."""
    matrix = np.asarray(matrix)
    inverse = np.zeros_like(matrix)
    rotation_t = np.swapaxes(matrix[..., :3, :3], -1, -2)
    inverse[..., :3, :3] = rotation_t
    inverse[..., :3, 3] = -np.einsum("...ij,...j->...i", rotation_t, matrix[..., :3, 3])
    inverse[..., 3, 3] = 1.0
    return inverse
