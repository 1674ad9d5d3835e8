"""Linear blend skinning of a mesh bound to a figure's segments.

A *bone* is a segment of the rest pose, from a node's parent to the node, carried by the
parent's world transform. Each vertex is bound to its four nearest bones, with weights
falling off as a Gaussian of how much farther each bone is than the nearest one
(``BLEND`` times the median bone length), so vertices around a joint blend the segments
it links and vertices along a segment follow that segment alone. The procedural skin
is one capsule around each bone.
"""

from dataclasses import dataclass

import numpy as np

from trackcore.kinematics import forward

INFLUENCES = 4
BLEND = 0.05


@dataclass(frozen=True)
class Skin:
    """A mesh bound to a hierarchy: rest vertices (V, 3), faces (T, 3), bones, weights (V, K)."""

    hierarchy: object
    vertices: np.ndarray
    faces: np.ndarray
    bone_nodes: np.ndarray
    influences: np.ndarray
    weights: np.ndarray
    rest_inverse: np.ndarray

    def deform(self, values):
        """Deformed vertices (V, 3) of the pose ``values`` (D,)."""
        world = forward(self.hierarchy, np.asarray(values, dtype=float)[None])[0]
        skinning = (world[self.bone_nodes] @ self.rest_inverse)[:, :3, :]
        blended = np.einsum("vk,vkij->vij", self.weights, skinning[self.influences])
        return np.einsum("vij,vj->vi", blended[:, :, :3], self.vertices) + blended[:, :, 3]


def bones(hierarchy):
    """Rest-pose segments (start (B, 3), end (B, 3)) and the node carrying each one."""
    world = forward(hierarchy, np.zeros((1, len(hierarchy.dofs))))[0]
    origins = world[:, :3, 3]
    parents = hierarchy.parent
    nodes = [i for i in range(len(hierarchy)) if parents[i] >= 0
             and np.linalg.norm(origins[i] - origins[parents[i]]) > 1e-9]
    carriers = parents[nodes]
    return origins[carriers], origins[nodes], carriers, world


def bind(hierarchy, vertices, faces):
    """A :class:`Skin` of the mesh (``vertices`` in the rest pose of ``hierarchy``)."""
    vertices = np.asarray(vertices, dtype=float).reshape(-1, 3)
    start, end, carriers, world = bones(hierarchy)
    distance = _distance_to_segments(vertices, start, end)
    count = min(INFLUENCES, len(carriers))
    nearest = np.argsort(distance, axis=1)[:, :count]
    near = np.take_along_axis(distance, nearest, axis=1)
    width = BLEND * max(np.median(np.linalg.norm(end - start, axis=1)), 1e-9)
    weights = np.exp(-(((near - near[:, :1]) / width) ** 2))
    weights /= weights.sum(axis=1, keepdims=True)
    return Skin(hierarchy, vertices, np.asarray(faces, dtype=np.uint32).reshape(-1, 3),
                carriers, nearest, weights, np.linalg.inv(world[carriers]))


def capsules(hierarchy, sides=12, rings=8, radius=0.18):
    """Procedural skin: (vertices, faces) of one capsule per bone, ``radius`` times its length."""
    start, end, _, _ = bones(hierarchy)
    vertices, faces = [], []
    for a, b in zip(start, end):
        length = np.linalg.norm(b - a)
        shape_vertices, shape_faces = _capsule(a, b, radius * length, sides, rings)
        faces.append(shape_faces + sum(len(v) for v in vertices))
        vertices.append(shape_vertices)
    return np.concatenate(vertices), np.concatenate(faces)


def _capsule(a, b, r, sides, rings):
    axis = (b - a) / np.linalg.norm(b - a)
    helper = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    # latitude from the pole at ``a`` (-pi/2) to the pole at ``b`` (+pi/2); hemispheres at the ends
    latitude = np.linspace(-np.pi / 2, np.pi / 2, 2 * rings + 2)
    centre = np.where(latitude[:, None] < 0, a, b)
    ring_radius = r * np.cos(latitude)
    along = r * np.sin(latitude)
    angle = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    circle = np.cos(angle)[:, None] * u + np.sin(angle)[:, None] * v
    points = (centre[:, None] + along[:, None, None] * axis
              + ring_radius[:, None, None] * circle[None]).reshape(-1, 3)
    rows, columns = len(latitude) - 1, sides
    i, j = np.meshgrid(np.arange(rows), np.arange(columns), indexing="ij")
    p00 = i * sides + j
    p01 = i * sides + (j + 1) % sides
    p10 = p00 + sides
    p11 = p01 + sides
    quads = np.stack([p00, p10, p11, p00, p11, p01], axis=-1).reshape(-1, 3)
    return points, quads


def _distance_to_segments(points, start, end):
    edge = end - start
    t = np.einsum("pbj,bj->pb", points[:, None] - start[None], edge) / np.einsum("bj,bj->b", edge, edge)
    closest = start[None] + np.clip(t, 0, 1)[..., None] * edge[None]
    return np.linalg.norm(points[:, None] - closest, axis=2)
