"""glTF 2.0 import (.glb, .gltf): the node tree and its animations, as a Motion.

Every animation is a take: the first is the motion's sequence, the others its further
sequences (kept by .trk, written back by glTF), each named after its animation.

A file written by trackcore carries its hierarchy in ``extras.trackcore``: the DOFs come
back under their own names and channel orders, translations from the ``CUBICSPLINE``
keys (value and slopes, a linear segment where both tangents are its chord), rotations
decomposed into the chain's Euler angles at every sample (then the Euler filter). Any
other file becomes one joint per node: a translation channel gives it three position
DOFs, a rotation (animated, or a rest rotation) three rotation DOFs in ZYX order, named
as BVH would (``<node>.Xposition``, ``<node>.Zrotation``), so every verb, BVH export
included, works on it. Static uniform scales (within 1e-4, as Blender writes them) are
baked into the offsets; an animated scale that moves a node's children is refused, a
constant one ignored; meshes and cameras are left out. Buffers are read from the GLB chunk, from
``data:`` URIs, or from a plain file name beside the .gltf (never any other path).
"""

import base64
import math
import warnings
from pathlib import Path
from urllib.parse import unquote

import numpy as np
from scipy.spatial.transform import Rotation

from trackcore.errors import FormatError, HierarchyError, TrackError
from trackcore.euler import euler_filter
from trackcore.formats import read_bytes
from trackcore.formats.gltf import _pygltflib
from trackcore.formats.rig import rig_of, translation_terms
from trackcore.hierarchy import ROTATIONAL, TRANSLATIONAL, Group, Hierarchy, Node, NodeType
from trackcore.sequence import Motion, Sequence
from trackcore.track import SlopeMode, Track, is_number

_DTYPES = {5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
_NORMALIZED = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}
_WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_MODES = {"LINEAR": SlopeMode.LINEAR, "STEP": SlopeMode.STEPPED, "CUBICSPLINE": SlopeMode.FREE}
_GENERIC_ORDER = "ZYX"
MAX_RATE = 1e6  # Hz: samples closer than 1 us are a broken file, not a motion (as a BVH frame time)
MAX_TIME = 1e9  # seconds: a time base beyond this is a broken file
UNIFORM = 1e-4  # a scale whose factors differ by less (relatively) is uniform: Blender writes 1.0000243


def read(path):
    """Read a .glb or .gltf file into a Motion; FormatError names the file and what is wrong."""
    lib = _pygltflib()
    path = Path(path)
    data = read_bytes(path)
    try:
        if path.suffix.lower() == ".glb" or data[:4] == b"glTF":
            gltf = lib.GLTF2.load_from_bytes(data)
        else:
            gltf = lib.GLTF2.gltf_from_json(data.decode("utf-8-sig"))
    except Exception as error:  # pygltflib raises whatever its parsers raise
        raise FormatError(f"not a readable glTF file ({type(error).__name__}: {error})", path) from None
    try:
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # what overflows is refused below
            return _Reader(gltf, path).motion()
    except (KeyError, IndexError, TypeError, ValueError, AttributeError) as error:
        raise FormatError(f"ill-formed glTF content ({type(error).__name__}: {error})", path) from None


class _Reader:
    def __init__(self, gltf, path):
        self.gltf, self.path = gltf, path
        self.buffers = [self._buffer(k, b) for k, b in enumerate(gltf.buffers or [])]
        self.extras = _trackcore_extras(gltf)
        self.takes = [self._take(k, animation) for k, animation in enumerate(gltf.animations or [])] or \
            [_Take({}, self._timing(0, self.extras), None)]
        self.animated = {}  # node -> the paths any take animates
        for take in self.takes:
            for node, paths in take.channels.items():
                self.animated.setdefault(node, set()).update(paths)

    def _take(self, number, animation):
        """Animation ``number`` as a take; a file of trackcore's first version kept the first one's time base
        in the root extras."""
        extras = _trackcore_extras(animation) or (self.extras if number == 0 else {})
        return _Take(self._channels(number, animation), self._timing(number, extras), animation.name)

    def _timing(self, number, extras):
        """The time base trackcore wrote for animation ``number``, each number checked."""
        bounds = {"shift": (-MAX_TIME, MAX_TIME), "first": (-MAX_TIME, MAX_TIME), "rate": (1.0 / MAX_TIME, MAX_RATE),
                  "frame_time": (1.0 / MAX_RATE, MAX_TIME)}
        timing = {}
        for key, (low, high) in bounds.items():
            value = extras.get(key)
            if value is None:
                continue
            if not is_number(value) or not low <= value <= high:
                raise FormatError(f"animation {number}: extras.trackcore.{key} must be a number from {low:g} to "
                                  f"{high:g}, not {value!r}", self.path)
            timing[key] = float(value)
        return timing

    # -- bytes ------------------------------------------------------------------------
    def _buffer(self, k, buffer):
        uri = buffer.uri
        if uri is None:
            blob = self.gltf.binary_blob()
            if k != 0 or blob is None:
                raise FormatError(f"buffer {k} has no data", self.path)
            return bytes(blob)
        if uri.startswith("data:"):
            head, _, body = uri.partition(",")
            if not head.endswith(";base64"):
                raise FormatError(f"buffer {k}: only base64 data URIs are read", self.path)
            try:
                return base64.b64decode(body, validate=True)
            except ValueError:
                raise FormatError(f"buffer {k}: its data URI is not valid base64", self.path) from None
        name = unquote(uri)
        if "/" in name or "\\" in name or name in ("", ".", "..") or ":" in name:
            raise FormatError(f"buffer {k}: {uri!r} is not a plain file name beside the .gltf", self.path)
        return read_bytes(self.path.parent / name)

    def accessor(self, index):
        """An accessor's data as float64 (count, width)."""
        accessor = self.gltf.accessors[index]
        if accessor.sparse is not None:
            raise FormatError(f"accessor {index}: sparse accessors are not read", self.path)
        width = _WIDTHS[accessor.type]
        dtype = np.dtype(_DTYPES[accessor.componentType])
        count = int(accessor.count)
        if accessor.bufferView is None:
            return np.zeros((count, width))
        view = self.gltf.bufferViews[accessor.bufferView]
        data = self.buffers[view.buffer]
        start = (view.byteOffset or 0) + (accessor.byteOffset or 0)
        stride = view.byteStride or dtype.itemsize * width
        end = start + stride * (count - 1) + dtype.itemsize * width if count else start
        if start < 0 or end > len(data) or end > (view.byteOffset or 0) + view.byteLength:
            raise FormatError(f"accessor {index} reaches past its buffer view", self.path)
        rows = np.ndarray((count, width), dtype=dtype, buffer=data, offset=start,
                          strides=(stride, dtype.itemsize)).astype(float)
        if accessor.normalized and accessor.componentType in _NORMALIZED:
            rows = np.maximum(rows / _NORMALIZED[accessor.componentType], -1.0)
        if not np.all(np.isfinite(rows)):
            raise FormatError(f"accessor {index} holds a number that is not finite", self.path)
        return rows

    # -- the node tree and its animation -----------------------------------------------------
    def _channels(self, number, animation):
        """{node: {"translation"|"rotation": (times, values, in, out, interpolation)}} of an animation."""
        out = {}
        for channel in animation.channels:
            target = channel.target
            if target.node is None or target.path not in ("translation", "rotation", "scale"):
                continue
            sampler = animation.samplers[channel.sampler]
            if target.path == "scale":
                self._still_scale(number, target.node, self.accessor(sampler.output))
                continue
            times = self.accessor(sampler.input)[:, 0]
            values = self.accessor(sampler.output)
            interpolation = sampler.interpolation or "LINEAR"
            if interpolation not in _MODES:
                raise FormatError(f"animation {number} sampler {channel.sampler}: unknown interpolation "
                                  f"{interpolation!r}", self.path)
            if np.any(np.diff(times) <= 0):
                raise FormatError(f"animation {number} sampler {channel.sampler}: times do not increase", self.path)
            if times.size and np.abs(times).max() > MAX_TIME:
                raise FormatError(f"animation {number} sampler {channel.sampler}: a time beyond {MAX_TIME:g} s",
                                  self.path)
            if interpolation == "CUBICSPLINE":
                keys = values.reshape(times.size, 3, -1)
                channel_data = (times, keys[:, 1], keys[:, 0], keys[:, 2], interpolation)
            else:
                channel_data = (times, values.reshape(times.size, -1), None, None, interpolation)
            out.setdefault(target.node, {})[target.path] = channel_data
        return out

    def _still_scale(self, number, index, scales):
        """Refuse an animated scale that moves the node's children (Blender writes a constant one everywhere)."""
        node = self.gltf.nodes[index]
        rest = self.rest(index)[2]
        if node.children and np.abs(scales / np.where(rest != 0, rest, 1) - 1).max(initial=0) > UNIFORM:
            raise FormatError(f"animation {number}: node {index} ({node.name}) is scaled over time, which moves its "
                              "children and is not read", self.path)

    def rest(self, index):
        """A node's rest (translation (3,), rotation, scale (3,))."""
        node = self.gltf.nodes[index]
        if node.matrix is not None and len(node.matrix) == 16:
            matrix = np.array(node.matrix, float).reshape(4, 4).T
            scale = np.linalg.norm(matrix[:3, :3], axis=0)
            return matrix[:3, 3], Rotation.from_matrix(matrix[:3, :3] / scale), scale
        translation = np.array(node.translation if node.translation is not None else [0, 0, 0], float)
        rotation = Rotation.from_quat(node.rotation if node.rotation is not None else [0, 0, 0, 1])
        scale = np.array(node.scale if node.scale is not None else [1, 1, 1], float)
        return translation, rotation, scale

    def motion(self):
        hierarchy = self._stored_hierarchy()
        if hierarchy is not None and self.extras.get("frames") == 0:  # a skeleton without motion
            return self._motion(hierarchy, [{}])
        if hierarchy is not None:
            stored = _Stored(self, hierarchy)
            if stored.invertible():
                return self._motion(hierarchy, [stored.tracks(take) for take in self.takes])
        hierarchy, placement = self._generic_hierarchy()
        return self._motion(hierarchy, [_generic_tracks(self, take, placement) for take in self.takes])

    def _motion(self, hierarchy, takes):
        """The Motion of one set of tracks per take."""
        sequences = []
        for k, (take, tracks) in enumerate(zip(self.takes, takes)):
            try:
                sequence = Sequence.from_tracks(tracks, rate=take.rate, meta={"name": str(take.name)} if take.name else None)
                sequences.append(euler_filter(sequence, hierarchy))
            except TrackError as error:
                raise FormatError(f"animation {k} does not make tracks: {error}", self.path) from None
        first = self.takes[0]
        frame_time = first.timing.get("frame_time") or (1.0 / first.rate if first.rate else None)
        return Motion(hierarchy, sequences[0], source=str(self.path), meta={"format": "gltf", "frame_time": frame_time},
                      extra_sequences=sequences[1:])

    def _stored_hierarchy(self):
        data = self.extras.get("hierarchy")
        if not isinstance(data, dict):
            return None
        try:
            hierarchy = Hierarchy.from_dict(data)
        except HierarchyError as error:
            raise FormatError(f"extras.trackcore.hierarchy: {error}", self.path) from None
        names = [node.name for node in self.gltf.nodes]
        if rig_of(hierarchy).names != self.extras.get("joints") or \
                any(name not in names for name in self.extras.get("joints", [])):
            return None
        return hierarchy

    def _generic_hierarchy(self):
        """One group per node of the scene (translation DOFs if animated, rotation DOFs if it turns)."""
        gltf = self.gltf
        scene = gltf.scenes[gltf.scene or 0] if gltf.scenes else None
        roots = list(scene.nodes) if scene is not None else \
            sorted(set(range(len(gltf.nodes))) - {c for n in gltf.nodes for c in n.children or []})
        nodes, groups, placement, used = [], [], {}, set()
        stack = [(index, None, 1.0) for index in reversed(roots)]
        seen = set()
        while stack:
            index, parent, parent_scale = stack.pop()
            if index in seen:
                raise FormatError(f"node {index} appears twice in the node tree", self.path)
            seen.add(index)
            node = gltf.nodes[index]
            if node.mesh is not None and not node.children and index not in self.animated:
                continue
            translation, rotation, scale = self.rest(index)
            if not np.allclose(scale, scale[0], rtol=UNIFORM):
                raise FormatError(f"node {index} ({node.name}): a non-uniform scale cannot be read", self.path)
            name = _unique(node.name or f"node{index}", used)
            animated = self.animated.get(index, set())
            moves = "translation" in animated
            turns = "rotation" in animated or not np.allclose(rotation.as_quat()[:3], 0, atol=1e-9)
            channels = (["Xposition", "Yposition", "Zposition"] if moves else []) + \
                ([f"{axis}rotation" for axis in _GENERIC_ORDER] if turns else [])
            first = len(nodes)
            nodes.append(Node(name, NodeType.NEUTRAL, parent, tuple([0.0] * 3 if moves else translation * parent_scale)))
            for channel in channels:
                axis = np.eye(3)["XYZ".index(channel[0])]
                kind = TRANSLATIONAL if channel.endswith("position") else ROTATIONAL
                nodes.append(Node(f"{name}.{channel}", NodeType.JOINT, nodes[-1].name, axis=tuple(axis), kind=kind))
            groups.append(Group(name, list(range(first, len(nodes))), len(nodes) - 1,
                                {"offset": [float(x) for x in translation * parent_scale], "channels": channels}))
            placement[name] = (index, parent_scale, moves, turns)
            for child in reversed(node.children or []):
                stack.append((child, nodes[-1].name, parent_scale * float(scale[0])))
        if not groups:
            raise FormatError("no node to read as a joint", self.path)
        return Hierarchy(nodes, groups, name=self.path.stem, units="m", meta={"format": "gltf"}), placement


class _Take:
    """One animation: its channels by node, the time base trackcore wrote for it (if it did), and its first
    instant ``start``, where a DOF the animation leaves at rest is keyed."""

    def __init__(self, channels, timing, name):
        self.channels, self.timing, self.name = channels, timing, name
        self.rate = timing.get("rate") or _rate_of(channels)
        first = min((c[0][0] for node in channels.values() for c in node.values() if c[0].size), default=0.0)
        self.start = float(self.times([first])[0])

    def times(self, file_times):
        """File times as the take's times: shifted back, snapped to the frame grid where within float32."""
        times = np.asarray(file_times, float) + self.timing.get("shift", 0.0)
        rate, first = self.timing.get("rate"), self.timing.get("first")
        if rate is not None and first is not None:
            grid = first + np.round((times - first) * rate) / rate
            close = np.abs(grid - times) <= 1e-6 + 2.5e-7 * np.abs(times)
            times = np.where(close, grid, times)
        return times


class _Stored:
    """The DOF tracks of a file written by trackcore, from its own hierarchy's chains."""

    def __init__(self, reader, hierarchy):
        self.reader, self.h = reader, hierarchy
        self.rig = rig_of(hierarchy)
        names = [node.name for node in reader.gltf.nodes]
        self.node_of_joint = [names.index(name) for name in self.rig.names]
        self.chains = {joint: self._chain(joint, group) for joint, group in enumerate(self.rig.groups)
                       if group is not None}

    def invertible(self):
        """Whether every group's chain can be read back as its own DOFs."""
        return all(chain is not None for chain in self.chains.values())

    def tracks(self, take):
        tracks = {}
        for joint, (translations, rotations) in self.chains.items():
            tracks.update(self._translation_tracks(take, joint, *translations))
            tracks.update(self._rotation_tracks(take, joint, rotations))
        return tracks

    def _chain(self, joint, group):
        """((constant, [(dof, axis)]), [(dof, axis index, sign)]) when the chain can be inverted, else None."""
        h = self.h
        terms = translation_terms(h, self.rig, joint)
        if terms is None:
            return None
        rotations = []
        for i in group.nodes:
            if h.type[i] == NodeType.FREE or (rotations and h.translational[i]):
                return None
            if h.type[i] == NodeType.JOINT and not h.translational[i]:
                k = int(np.argmax(np.abs(h.axis[i])))
                if not np.isclose(abs(h.axis[i][k]), 1.0) or (rotations and rotations[-1][1] == k):
                    return None
                rotations.append((h.nodes[i].name, k, float(np.sign(h.axis[i][k]))))
        if len(rotations) > 3 or len({k for _, k, _ in rotations}) != len(rotations):
            return None
        return terms, rotations

    def _translation_tracks(self, take, joint, constant, terms):
        if not terms:
            return {}
        axes = np.array([axis for _, axis in terms])
        solve = np.linalg.pinv(axes.T)
        animated = take.channels.get(self.node_of_joint[joint], {}).get("translation")
        if animated is None:
            translation = self.reader.rest(self.node_of_joint[joint])[0]
            values = solve @ (translation - constant)
            return {name: Track([take.start], [values[j]]) for j, (name, _) in enumerate(terms)}
        file_times, values, left, right, interpolation = animated
        times = take.times(file_times)
        dof_values = (values - constant) @ solve.T
        if interpolation != "CUBICSPLINE":
            return {name: Track(times, dof_values[:, j], modes=_MODES[interpolation]) for j, (name, _) in enumerate(terms)}
        return {name: _hermite(times, dof_values[:, j], (left @ solve.T)[:, j], (right @ solve.T)[:, j])
                for j, (name, _) in enumerate(terms)}

    def _rotation_tracks(self, take, joint, rotations):
        if not rotations:
            return {}
        animated = take.channels.get(self.node_of_joint[joint], {}).get("rotation")
        if animated is None:
            times = [take.start]
            rotation = self.reader.rest(self.node_of_joint[joint])[1]
            mode = SlopeMode.CARDINAL
        else:
            file_times, quaternions, _, _, interpolation = animated
            times = take.times(file_times)
            rotation = Rotation.from_quat(quaternions)
            mode = SlopeMode.STEPPED if interpolation == "STEP" else SlopeMode.CARDINAL
        angles = euler_angles(rotation, [k for _, k, _ in rotations]) * [s for _, _, s in rotations]
        angles = np.atleast_2d(angles)
        return {name: Track(times, angles[:, j], modes=mode) for j, (name, _, _) in enumerate(rotations)}


def euler_angles(rotation, axes):
    """Angles (F, n) about intrinsic cardinal ``axes`` (indices, n <= 3, no axis twice) giving ``rotation``.

    Fewer than three axes are completed with the missing ones; of the two equivalent
    triples, the one whose added angles are nearer zero is kept.
    """
    order = list(axes) + [k for k in range(3) if k not in axes]
    with warnings.catch_warnings():  # at gimbal lock scipy still gives one exact triple, and says so
        warnings.simplefilter("ignore", UserWarning)
        primary = np.atleast_2d(rotation.as_euler("".join("XYZ"[k] for k in order)))
    if len(axes) == 3:
        return primary
    other = primary + [math.pi, 0.0, math.pi]
    other[:, 1] = math.pi - primary[:, 1]
    other = (other + math.pi) % (2 * math.pi) - math.pi
    extra = slice(len(axes), 3)
    pick = np.abs(other[:, extra]).sum(axis=1) < np.abs(primary[:, extra]).sum(axis=1)
    return np.where(pick[:, None], other, primary)[:, :len(axes)]


def _hermite(times, values, left, right):
    """A Track of CUBICSPLINE keys: FREE with the out tangent (the in tangent at the last key); a key
    starts a linear segment where its out tangent and the next key's in tangent both equal the chord."""
    modes = np.full(times.size, SlopeMode.FREE, np.int8)
    right = np.r_[right[:-1], left[-1:]]  # glTF ignores the last out tangent: the curve ends with the in one
    if times.size > 1:
        chord = np.diff(values) / np.diff(times)
        scale = 1e-5 * max(np.abs(chord).max(), np.abs(right).max(), 1e-9)
        linear = (np.abs(right[:-1] - chord) <= scale) & (np.abs(left[1:] - chord) <= scale)
        modes[:-1][linear] = SlopeMode.LINEAR
    return Track(times, values, right, modes)


def _generic_tracks(reader, take, placement):
    """One take's tracks on the hierarchy of :meth:`_Reader._generic_hierarchy`; a node that another take
    moves or turns holds its rest translation or rotation in this one."""
    tracks = {}
    for name, (index, parent_scale, moves, turns) in placement.items():
        animated = take.channels.get(index, {})
        if moves and "translation" not in animated:
            times, rest = [take.start], reader.rest(index)[0] * parent_scale
            tracks.update({f"{name}.{axis}position": Track(times, [rest[k]]) for k, axis in enumerate("XYZ")})
        elif moves:
            file_times, values, left, right, interpolation = animated["translation"]
            times = take.times(file_times)
            for k, axis in enumerate("XYZ"):
                channel = f"{name}.{axis}position"
                if interpolation == "CUBICSPLINE":
                    tracks[channel] = _hermite(times, values[:, k] * parent_scale, left[:, k] * parent_scale,
                                               right[:, k] * parent_scale)
                else:
                    tracks[channel] = Track(times, values[:, k] * parent_scale, modes=_MODES[interpolation])
        if turns:
            if "rotation" in animated:
                file_times, quaternions, _, _, interpolation = animated["rotation"]
                times, rotation = take.times(file_times), Rotation.from_quat(quaternions)
                mode = SlopeMode.STEPPED if interpolation == "STEP" else SlopeMode.CARDINAL
            else:
                times, rotation, mode = [take.start], reader.rest(index)[1], SlopeMode.CARDINAL
            angles = np.atleast_2d(euler_angles(rotation, ["XYZ".index(a) for a in _GENERIC_ORDER]))
            for k, axis in enumerate(_GENERIC_ORDER):
                tracks[f"{name}.{axis}rotation"] = Track(times, angles[:, k], modes=mode)
    return tracks


def _trackcore_extras(item):
    """The ``extras.trackcore`` map of a glTF object, or {}."""
    extras = item.extras if isinstance(item.extras, dict) else {}
    return extras.get("trackcore") if isinstance(extras.get("trackcore"), dict) else {}


def _rate_of(channels):
    """The rate of the densest sampler (1 / its median step, a whole number of Hz where it is within float32
    rounding of one); None without animation or above ``MAX_RATE``."""
    steps = [np.median(np.diff(c[0])) for node in channels.values() for c in node.values() if c[0].size > 1]
    if not steps:
        return None
    rate = float(1.0 / min(steps))
    if abs(rate - round(rate)) <= 1e-5 * rate:  # 24 Hz, not the 23.999997 of float32 times
        rate = float(round(rate))
    return rate if rate <= MAX_RATE else None


def _unique(name, used):
    candidate, k = name, 1
    while candidate in used:
        k += 1
        candidate = f"{name}_{k}"
    used.add(candidate)
    return candidate
