"""glTF 2.0 export (.glb, or .gltf with the buffer embedded), through pygltflib.

The figure is a skin: one node per rig joint (:mod:`trackcore.formats.rig`) holding its
rest local transform, the inverse bind matrices of the rest pose. Each take (the sequence,
then a .trk's further sequences) is one animation, named by its ``meta["name"]``, its time
base in the animation's ``extras.trackcore``: a joint's translation, where it is a sum of translational DOFs, is a
``CUBICSPLINE`` sampler on the DOFs' own keys (their slopes as tangents, so the curve
is the same Hermite curve); otherwise it is sampled at the frame rate. Rotations are
sampled at the frame rate as unit quaternions, each on the same side as the one before
(``LINEAR``, which glTF plays as slerp). An optional skinned mesh (a bound skin, as
``track deform`` makes) goes on a root node. The root ``extras.trackcore`` keeps the
hierarchy (names, axes, channel orders) and the time base, so :mod:`gltf_read` can give
back the same DOFs; other readers ignore it. glTF is Y up, in metres (``--scale``).
"""

import base64
import json
from pathlib import Path

import numpy as np

from trackcore.errors import FormatError
from trackcore.formats import plain
from trackcore.formats.atomic import atomic_writer
from trackcore.formats.rig import (continuous_quaternions, local_matrices, pose_values, rest_world, rig_of,
                                   skin_influences, translation_curve)

FLOAT, UNSIGNED_SHORT, UNSIGNED_INT = 5126, 5123, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
EXTRAS_VERSION = 1


def _pygltflib():
    try:
        import pygltflib
    except ImportError:
        raise FormatError("glTF needs pygltflib: pip install 'trackcore[gltf]'") from None
    return pygltflib


class _Buffer:
    """One binary buffer and its views and accessors, filled as the file is built."""

    def __init__(self, gltf, lib):
        self.gltf, self.lib, self.data = gltf, lib, bytearray()

    def add(self, array, kind, component=FLOAT, target=None, bounds=False):
        """An accessor of ``array`` (rows of ``kind``: SCALAR, VEC3, VEC4, MAT4); its index."""
        dtype = {FLOAT: "<f4", UNSIGNED_SHORT: "<u2", UNSIGNED_INT: "<u4"}[component]
        array = np.ascontiguousarray(array, dtype=dtype)
        self.data.extend(b"\0" * (-len(self.data) % 4))
        view = self.lib.BufferView(buffer=0, byteOffset=len(self.data), byteLength=array.nbytes, target=target)
        self.data.extend(array.tobytes())
        self.gltf.bufferViews.append(view)
        rows = array.reshape(len(array), -1) if array.ndim > 1 else array.reshape(-1, 1)
        accessor = self.lib.Accessor(bufferView=len(self.gltf.bufferViews) - 1, componentType=component,
                                     count=len(array), type=kind)
        if bounds:
            accessor.min = rows.min(axis=0).astype(float).tolist()
            accessor.max = rows.max(axis=0).astype(float).tolist()
            if component != FLOAT:
                accessor.min, accessor.max = [int(x) for x in accessor.min], [int(x) for x in accessor.max]
        self.gltf.accessors.append(accessor)
        return len(self.gltf.accessors) - 1


def write(path, motion, skin=None, rate=None):
    """Write ``motion`` as .glb or .gltf (buffer embedded) atomically.

    ``skin``: a bound mesh (:func:`trackcore.nodes.skin.bind`) or None; ``rate``: the rate rotations
    are sampled at (default: the sequence's nominal rate).
    """
    lib = _pygltflib()
    path = Path(path)
    h, sequence = motion.hierarchy, motion.sequence
    if h.meta.get("up") == "z":
        raise FormatError("glTF is Y up by its specification: write it without --up z", path)
    rig = rig_of(h)
    if not len(rig):
        raise FormatError("the figure has no joints to write", path)
    gltf = lib.GLTF2(asset=lib.Asset(generator="trackcore"), scene=0)
    buffer = _Buffer(gltf, lib)
    rest = local_matrices(h, rig, np.zeros((1, len(h.dofs))))[0]
    rest_q = continuous_quaternions(rest)
    for k, name in enumerate(rig.names):
        node = lib.Node(name=name, children=[int(c) for c in np.flatnonzero(rig.parents == k)])
        if np.any(rest[k, :3, 3]):
            node.translation = rest[k, :3, 3].tolist()
        if not np.allclose(rest_q[k], [0, 0, 0, 1]):
            node.rotation = rest_q[k].tolist()
        gltf.nodes.append(node)
    roots = [int(k) for k in np.flatnonzero(rig.parents < 0)]
    inverse_bind = np.linalg.inv(rest_world(h, rig))
    gltf.skins.append(lib.Skin(name=h.name, joints=list(range(len(rig))), skeleton=roots[0] if len(roots) == 1 else None,
                               inverseBindMatrices=buffer.add(np.swapaxes(inverse_bind, 1, 2).reshape(-1, 16), "MAT4")))
    for k, take in enumerate((sequence, *motion.extra_sequences)):
        if take.times.size:
            _animation(gltf, lib, buffer, motion.replace(sequence=take), rig, rest, rate,
                       f"{h.name}_{k + 1}" if k else h.name)
    if skin is not None:
        roots.append(_mesh(gltf, lib, buffer, h, rig, skin))
    gltf.scenes.append(lib.Scene(name=h.name, nodes=roots))
    gltf.extras = {"trackcore": {**_time_base(motion, rate), "version": EXTRAS_VERSION,
                                 "hierarchy": json.loads(json.dumps(h.to_dict(), default=plain)),
                                 "joints": rig.names}}
    blob = bytes(buffer.data) + b"\0" * (-len(buffer.data) % 4)
    gltf.buffers.append(lib.Buffer(byteLength=len(blob)))
    if path.suffix.lower() == ".glb":
        gltf.set_binary_blob(blob)
        content = b"".join(gltf.save_to_bytes())
    else:
        gltf.buffers[0].uri = "data:application/octet-stream;base64," + base64.b64encode(blob).decode("ascii")
        content = gltf.gltf_to_json().encode("utf-8")
    with atomic_writer(path) as handle:
        handle.write(content)


def _time_base(motion, rate):
    """What trackcore's reader needs to give a take back its own times: the shift of the file's times
    (glTF times start at 0 or later), the first instant, the rate, the frame count and frame time."""
    sequence = motion.sequence
    frame_time = 1.0 / rate if rate else motion.meta.get("frame_time")
    return {"shift": min(sequence.start, 0.0), "first": sequence.start, "rate": rate or sequence.rate,
            "frames": int(sequence.frame_times(rate).size), "frame_time": frame_time}


def _animation(gltf, lib, buffer, motion, rig, rest, rate, fallback_name):
    """One animation: a channel for each joint translation or rotation that leaves its rest value (the
    first joint's rotation at least, so that a still take keeps its span)."""
    h, sequence = motion.hierarchy, motion.sequence
    timing = _time_base(motion, rate)
    start = timing["shift"]
    frames = sequence.frame_times(rate)
    local = local_matrices(h, rig, pose_values(motion, frames))
    size = max(np.abs(rest[:, :3, 3]).max(), 1.0)
    frame_input = []
    animation = lib.Animation(name=sequence.meta.get("name") or fallback_name, extras={"trackcore": timing})

    def frame_times():
        if not frame_input:
            frame_input.append(buffer.add(frames - start, "SCALAR", bounds=True))
        return frame_input[0]

    def channel(joint, target, times_index, output, interpolation):
        animation.samplers.append(lib.AnimationSampler(input=times_index, output=output, interpolation=interpolation))
        animation.channels.append(lib.AnimationChannel(
            sampler=len(animation.samplers) - 1, target=lib.AnimationChannelTarget(node=joint, path=target)))

    def rotation(joint):
        channel(joint, "rotation", frame_times(), buffer.add(continuous_quaternions(local[:, joint]), "VEC4"), "LINEAR")

    for joint in range(len(rig)):
        curve = translation_curve(motion, rig, joint)
        if curve is not None and curve[0].size > 1:
            times, values, left, right = curve
            keys = np.stack([left, values, right], axis=1).reshape(-1, 3)
            channel(joint, "translation", buffer.add(times - start, "SCALAR", bounds=True),
                    buffer.add(keys, "VEC3"), "CUBICSPLINE")
        elif np.abs(local[:, joint, :3, 3] - rest[joint, :3, 3]).max() > 1e-9 * size:
            channel(joint, "translation", frame_times(), buffer.add(local[:, joint, :3, 3], "VEC3"), "LINEAR")
        if np.abs(local[:, joint, :3, :3] - rest[joint, :3, :3]).max() > 1e-9:
            rotation(joint)
    if not animation.channels:
        rotation(0)
    gltf.animations.append(animation)


def _mesh(gltf, lib, buffer, h, rig, skin):
    """A skinned mesh node at the scene root; its index."""
    vertices = np.asarray(skin.vertices, dtype=float)
    faces = np.asarray(skin.faces, dtype=np.int64)
    corners = vertices[faces]
    area = np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
    faces = faces[area > 1e-12 * max(np.ptp(vertices, axis=0).max(), 1e-12) ** 2]
    normals = _vertex_normals(vertices, faces)
    joints, weights = skin_influences(skin, rig, h)
    attributes = lib.Attributes(
        POSITION=buffer.add(vertices, "VEC3", target=ARRAY_BUFFER, bounds=True),
        NORMAL=buffer.add(normals, "VEC3", target=ARRAY_BUFFER),
        JOINTS_0=buffer.add(joints, "VEC4", UNSIGNED_SHORT, ARRAY_BUFFER),
        WEIGHTS_0=buffer.add(weights, "VEC4", target=ARRAY_BUFFER))
    indices = buffer.add(faces.reshape(-1), "SCALAR", UNSIGNED_INT, ELEMENT_ARRAY_BUFFER)
    gltf.materials.append(lib.Material(name="skin", doubleSided=False,
                                       pbrMetallicRoughness=lib.PbrMetallicRoughness(
                                           baseColorFactor=[0.8, 0.62, 0.5, 1.0], metallicFactor=0.0,
                                           roughnessFactor=0.8)))
    gltf.meshes.append(lib.Mesh(name=f"{h.name}_skin", primitives=[lib.Primitive(
        attributes=attributes, indices=indices, material=len(gltf.materials) - 1)]))
    gltf.nodes.append(lib.Node(name=f"{h.name}_mesh", mesh=len(gltf.meshes) - 1, skin=0))
    return len(gltf.nodes) - 1


def _vertex_normals(vertices, faces):
    """Area-weighted vertex normals; a vertex on no face gets +Y."""
    corners = vertices[faces]
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, faces[:, k], face)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(length > 0, normals / np.where(length > 0, length, 1), [0.0, 1.0, 0.0])
    return normals
