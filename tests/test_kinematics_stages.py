"""Forward kinematics stage by stage: the cosines and sines from half-angle tangents are numpy's to
within a few units of 1e-16 at any angle, and a wide figure (many nodes of every kind in each stage,
held at a motion root or not) is placed as the plain product of local matrices places it."""

import numpy as np
from hypothesis import given, settings, strategies as st

from trackcore import kinematics
from trackcore.hierarchy import ROTATIONAL, TRANSLATIONAL, Hierarchy, Node, NodeType

from kinematics_helpers import world_by_products

angles = st.floats(-1e15, 1e15, allow_nan=False) | st.floats(-10, 10)


@given(st.lists(angles, min_size=1, max_size=50), st.booleans())
@settings(max_examples=200, deadline=None)
def test_half_angle_cosines_and_sines_are_numpys(values, negative):
    a = np.array([values])
    signs = np.array([[-1.0 if negative else 1.0]])
    cos, sin = kinematics._cos_sin(a, signs)
    assert np.abs(cos - np.cos(a)).max() <= 5e-16
    assert np.abs(sin - signs * np.sin(a)).max() <= 5e-16


def wide_figure(joints, seed=0):
    """A tree of ``joints`` joints, each a NEUTRAL offset and a mix of cardinal, negative, oblique and
    sliding JOINTs or a FREE node, with up to four children each: its stages hold nodes of every kind."""
    rng = np.random.default_rng(seed)
    nodes = []
    for j in range(joints):
        parent = None if j == 0 else f"j{(j - 1) // 4}.top"
        nodes.append(Node(f"j{j}", NodeType.NEUTRAL, parent, tuple(rng.uniform(-1, 1, 3))))
        last = f"j{j}"
        for k, kind in enumerate(rng.choice(["x", "-y", "z", "oblique", "slide", "free"], size=2)):
            name = f"j{j}.{k}"
            if kind == "free":
                c, s = np.cos(0.3 * j), np.sin(0.3 * j)
                rest = np.array([[c, -s, 0, 0.1], [s, c, 0, 0], [0, 0, 1, 0.2], [0, 0, 0, 1.0]])
                nodes.append(Node(name, NodeType.FREE, last, (0.0, 0.1, 0.0), transform=rest))
            elif kind == "oblique":
                nodes.append(Node(name, NodeType.JOINT, last, axis=tuple(rng.uniform(0.2, 1, 3)), kind=ROTATIONAL))
            elif kind == "slide":
                nodes.append(Node(name, NodeType.JOINT, last, axis=(0.0, 0.0, 1.0), kind=TRANSLATIONAL))
            else:
                axis = np.eye(3)["xyz".index(kind[-1])] * (-1 if kind.startswith("-") else 1)
                nodes.append(Node(name, NodeType.JOINT, last, axis=tuple(axis), kind=ROTATIONAL))
            last = name
        nodes.append(Node(f"j{j}.top", NodeType.NEUTRAL, last))
    return Hierarchy(nodes)


def test_a_wide_figure_is_placed_as_the_product_of_local_matrices_from_the_world_and_from_a_root():
    figure = wide_figure(300)
    values = np.random.default_rng(1).uniform(-3, 3, (3, len(figure.dofs)))
    world = world_by_products(figure, values)
    assert np.allclose(kinematics.forward(figure, values), world, atol=1e-9)
    leaf = len(figure) - 1
    held = kinematics.MotionRoot(leaf, world[:, leaf])
    assert np.allclose(kinematics.forward(figure, values, root=held), world, atol=1e-9)
    some = [5, leaf, 0, 5, 400]
    assert np.allclose(kinematics.positions(figure, values, some), world[:, some][..., :3, 3], atol=1e-9)
    assert np.allclose(kinematics.positions(figure, values, some, root=held), world[:, some][..., :3, 3], atol=1e-9)


def test_plans_kept_per_hierarchy_are_bounded_and_still_right(monkeypatch):
    figure = wide_figure(20)
    values = np.random.default_rng(2).uniform(-3, 3, (2, len(figure.dofs)))
    world = world_by_products(figure, values)
    monkeypatch.setattr(kinematics, "_PLANS_KEPT", 4)
    for node in range(len(figure)):
        assert np.allclose(kinematics.positions(figure, values, [node])[:, 0], world[:, node, :3, 3], atol=1e-9)
    assert len(kinematics._PLANS[figure]) == 4
