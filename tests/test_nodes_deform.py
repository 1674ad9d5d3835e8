"""The skin: binding, blend weights, rigid motion; and `track deform` as a process between a player and a viewer."""

import numpy as np
import pytest

from bus_helpers import SHARED_BVH, json_line
from trackcore import formats
from trackcore.bus import Subscriber
from trackcore.figure import humanoid
from trackcore.hierarchy import Hierarchy
from trackcore.nodes import obj, skin


@pytest.fixture(scope="module")
def figure():
    hierarchy = humanoid()
    return hierarchy, skin.bind(hierarchy, *skin.capsules(hierarchy))


def test_rest_pose_gives_the_rest_mesh_and_weights_are_convex(figure):
    hierarchy, bound = figure
    assert np.allclose(bound.deform(np.zeros(len(hierarchy.dofs))), bound.vertices, atol=1e-12)
    assert np.allclose(bound.weights.sum(axis=1), 1) and bound.weights.min() >= 0
    assert bound.faces.max() < len(bound.vertices)


def test_weights_blend_across_joints_and_are_pure_mid_segment(figure):
    hierarchy, bound = figure
    start, _, _, _ = skin.bones(hierarchy)
    top = bound.weights.max(axis=1)
    assert (top > 0.99).mean() > 0.2
    assert ((top > 0.3) & (top < 0.7)).sum() > 10 * len(start)


def test_a_vertex_bound_to_one_bone_moves_rigidly_with_it(figure):
    hierarchy, bound = figure
    pose = np.random.default_rng(1).uniform(-0.6, 0.6, len(hierarchy.dofs))
    moved = bound.deform(pose)
    pure = np.nonzero(bound.weights[:, 0] > 1 - 1e-9)[0]
    world = skin.forward(hierarchy, pose[None])[0]
    rest = skin.forward(hierarchy, np.zeros((1, len(hierarchy.dofs))))[0]
    for v in pure[:: max(1, len(pure) // 50)]:
        node = bound.bone_nodes[bound.influences[v, 0]]
        expected = (world[node] @ np.linalg.inv(rest[node]) @ np.append(bound.vertices[v], 1))[:3]
        assert np.allclose(moved[v], expected, atol=1e-9)
        assert np.isclose(np.linalg.norm(moved[v] - world[node][:3, 3]),
                          np.linalg.norm(bound.vertices[v] - rest[node][:3, 3]))


def test_obj_faces_are_split_into_triangles_with_relative_indices(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text("# a quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\nf -4 -3 -2\n")
    vertices, faces = obj.read(path)
    assert vertices.shape == (4, 3)
    assert faces.tolist() == [[0, 1, 2], [0, 2, 3], [0, 1, 2]]
    path.write_text("v 0 0 0\nf 1 2 3\n")
    with pytest.raises(obj.FormatError, match=":2: a face needs"):
        obj.read(path)


@pytest.mark.parametrize("mesh", ["capsules", "obj"])
def test_the_deformer_process_publishes_the_skin_of_every_played_pose(mesh, tmp_path, broker, processes,
                                                                      bus_config):
    source = SHARED_BVH / "sinusoidal_4joint.bvh"
    motion = formats.read(source)
    hierarchy = Hierarchy.from_dict(motion.hierarchy.to_dict())
    vertices, faces = skin.capsules(hierarchy, sides=5, rings=2)
    options = []
    if mesh == "obj":
        path = tmp_path / "skin.obj"
        path.write_text("".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in vertices.tolist())
                        + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces))
        options = ["--mesh", path]
    else:
        vertices, faces = skin.capsules(hierarchy)
    bound = skin.bind(hierarchy, vertices, faces)
    deformer = processes.start("deform", "--figure", "sine", "--json", *options)
    json_line(deformer)
    meshes, definitions = [], []
    with Subscriber(["mesh/sine"], bus_config) as viewer:
        player = processes.start("play", source, "--figure", "sine", "--loop", "--wait", "10", "--json")
        json_line(player)
        for message in viewer.messages(8):
            (definitions if message.kind == "meshdef" else meshes).append(message)
            if len(meshes) == 20:
                break
    assert len(meshes) == 20 and definitions and definitions[0].kind == "meshdef"
    assert {m["vertices"] for m in definitions} == {bound.vertices.astype("<f4").tobytes()}
    assert np.array_equal(np.frombuffer(definitions[0]["faces"], "<u4").reshape(-1, 3), bound.faces)
    _, values = motion.sequence.frames()
    for message in meshes:
        vertices = np.frombuffer(message["vertices"], "<f4").reshape(-1, 3)
        expected = bound.deform(values[message["n"] % len(values)])
        assert np.allclose(vertices, expected, atol=1e-4 * np.abs(expected).max())
