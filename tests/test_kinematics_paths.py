"""Forward kinematics computes only what is asked for: positions of any subset of nodes, under any
motion root, equal those of the whole figure's transforms, and those equal an independent product
of 4x4 local matrices down the tree."""

import numpy as np
from hypothesis import given, settings, strategies as st
from scipy.spatial.transform import Rotation

from trackcore.hierarchy import ROTATIONAL, TRANSLATIONAL, Hierarchy, Node, NodeType
from trackcore.kinematics import MotionRoot, forward_transforms, positions

from kinematics_helpers import values_for, world_by_products

axes = st.sampled_from([(1.0, 0, 0), (0, -1.0, 0), (0, 0, 1.0), (0.6, 0.0, -0.8), (0.48, 0.6, 0.64)])
lengths = st.lists(st.floats(-1, 1), min_size=3, max_size=3).map(tuple)


@st.composite
def figures(draw):
    """A random tree of NEUTRAL, rotational and translational JOINT and FREE nodes, and values for 1-3 frames."""
    nodes = [Node("n0", NodeType.NEUTRAL, None, draw(lengths))]
    for k in range(1, draw(st.integers(1, 12))):
        parent = f"n{draw(st.integers(0, k - 1))}"
        kind = draw(st.sampled_from(["neutral", "rotation", "slide", "free"]))
        if kind == "neutral":
            nodes.append(Node(f"n{k}", NodeType.NEUTRAL, parent, draw(lengths)))
        elif kind == "free":
            rest = np.eye(4)
            rest[:3, :3] = Rotation.from_rotvec(draw(lengths)).as_matrix()
            rest[:3, 3] = draw(lengths)
            nodes.append(Node(f"n{k}", NodeType.FREE, parent, draw(lengths), transform=rest))
        else:
            nodes.append(Node(f"n{k}", NodeType.JOINT, parent, draw(lengths), draw(axes),
                              ROTATIONAL if kind == "rotation" else TRANSLATIONAL))
    h = Hierarchy(nodes)
    return h, draw(values_for(h, draw(st.integers(1, 3))))


@settings(max_examples=80, deadline=None)
@given(figures(), st.data())
def test_positions_of_any_subset_equal_the_whole_figures_transforms(figure, data):
    h, values = figure
    world = world_by_products(h, values)
    rotations, translations = forward_transforms(h, values)
    assert np.allclose(rotations, world[..., :3, :3], atol=1e-12)
    assert np.allclose(translations, world[..., :3, 3], atol=1e-12)
    subset = data.draw(st.lists(st.integers(0, len(h) - 1), min_size=1, max_size=len(h)))
    assert np.allclose(positions(h, values, subset), translations[:, subset], atol=1e-12)


@settings(max_examples=80, deadline=None)
@given(figures(), st.data())
def test_a_motion_root_holds_its_node_and_keeps_every_other_relative_placement(figure, data):
    h, values = figure
    node = data.draw(st.integers(0, len(h) - 1))
    held = np.eye(4)
    held[:3, :3] = Rotation.from_rotvec(data.draw(lengths)).as_matrix()
    held[:3, 3] = data.draw(lengths)
    world = world_by_products(h, values)
    expected = held @ np.linalg.inv(world[:, node])[:, None] @ world  # the whole figure moved rigidly
    rotations, translations = forward_transforms(h, values, MotionRoot(node, held))
    assert np.allclose(rotations, expected[..., :3, :3], atol=1e-9)
    assert np.allclose(translations, expected[..., :3, 3], atol=1e-9)
    subset = data.draw(st.lists(st.integers(0, len(h) - 1), min_size=1, max_size=len(h)))
    assert np.allclose(positions(h, values, subset, MotionRoot(node, held)), translations[:, subset], atol=1e-9)
