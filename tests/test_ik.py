"""The analytic Jacobian and the pseudo-inverse step, checked against finite differences and the algebra."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from trackcore.hierarchy import ROTATIONAL, TRANSLATIONAL, Hierarchy, Node, NodeType
from trackcore.ik import Damping, inverses, limited_step, pseudo_inverse_step, solve
from trackcore.jacobian import Chain
from trackcore.kinematics import forward_transforms, positions

cardinal = st.sampled_from([tuple(sign * e) for e in np.eye(3) for sign in (1.0, -1.0)])
unit = st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.2)
offset = st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3)


@st.composite
def chains(draw):
    """A random hierarchy: a trunk of joints, an optional branch, one or two end effectors."""
    axes = cardinal if draw(st.booleans()) else unit  # elementary rotations have their own fast path
    joints = draw(st.lists(st.tuples(axes, offset, st.booleans()), min_size=1, max_size=7))
    nodes, parent = [Node("base", NodeType.NEUTRAL, None, tuple(draw(offset)))], "base"
    for k, (axis, off, sliding) in enumerate(joints):
        kind = TRANSLATIONAL if sliding else ROTATIONAL
        nodes.append(Node(f"j{k}", NodeType.JOINT, parent, tuple(off), tuple(axis), kind))
        parent = f"j{k}"
    nodes.append(Node("tip", NodeType.NEUTRAL, parent, tuple(draw(offset))))
    effectors = ["tip"]
    if draw(st.booleans()) and len(joints) > 1:
        fork = f"j{draw(st.integers(0, len(joints) - 2))}"
        nodes.append(Node("fork", NodeType.JOINT, fork, tuple(draw(offset)), tuple(draw(unit)), ROTATIONAL))
        nodes.append(Node("tip2", NodeType.NEUTRAL, "fork", tuple(draw(offset))))
        effectors.append("tip2")
    h = Hierarchy(nodes)
    values = np.array(draw(st.lists(st.floats(-2, 2), min_size=len(h.dofs), max_size=len(h.dofs))))
    return h, Chain(h, "base", effectors), values


@settings(max_examples=60, deadline=None)
@given(chains())
def test_chain_pose_matches_the_figure_forward_kinematics(case):
    h, chain, values = case
    rotations, translations = forward_transforms(h, values[None])
    pose = chain.pose(values[chain.dofs])
    assert np.allclose(pose.origins, translations[0, chain.nodes], atol=1e-12)
    assert np.allclose(pose.rotations, rotations[0, chain.nodes], atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(chains())
def test_jacobian_matches_finite_differences(case):
    h, chain, values = case
    theta = values[chain.dofs]
    linear, angular = chain.jacobian(chain.pose(theta), orientation=True)
    step = 1e-6
    for j in range(theta.size):
        plus, minus = theta.copy(), theta.copy()
        plus[j] += step
        minus[j] -= step
        full_plus, full_minus = values.copy(), values.copy()
        full_plus[chain.dofs[j]] += step
        full_minus[chain.dofs[j]] -= step
        moved = (positions(h, full_plus[None], chain.effectors)[0]
                 - positions(h, full_minus[None], chain.effectors)[0]) / (2 * step)
        assert np.allclose(linear[:, :, j], moved, atol=1e-6)
        turned_plus = chain.pose(plus).rotations[chain.effector_nodes]
        turned_minus = chain.pose(minus).rotations[chain.effector_nodes]
        spin = [Rotation.from_matrix(a @ b.T).as_rotvec() / (2 * step) for a, b in zip(turned_plus, turned_minus)]
        assert np.allclose(angular[:, :, j], spin, atol=1e-6)


matrices = st.tuples(st.integers(1, 6), st.integers(1, 9), st.integers(0, 2**32 - 1))


@settings(max_examples=200, deadline=None)
@given(matrices)
def test_null_space_step_never_disturbs_the_main_task(shape):
    rows, cols, seed = shape
    rng = np.random.default_rng(seed)
    jacobian = rng.normal(size=(rows, cols))
    if rows > 1 and rng.random() < 0.3:  # a rank-deficient case: repeated row
        jacobian[-1] = jacobian[0]
    dz = rng.normal(size=cols)
    _, projector = inverses(jacobian)
    assert np.allclose(jacobian @ projector @ dz, 0.0, atol=1e-10 * np.abs(jacobian).max() * np.abs(dz).max())
    dx = rng.normal(size=rows)
    with_dz = pseudo_inverse_step(jacobian, dx, dz)
    without = pseudo_inverse_step(jacobian, dx)
    assert np.allclose(jacobian @ with_dz, jacobian @ without, atol=1e-9 * (1 + np.abs(dz).max()))


@settings(max_examples=100, deadline=None)
@given(matrices)
def test_undamped_away_from_singularities_the_inverse_is_the_pseudo_inverse(shape):
    rows, cols, seed = shape
    jacobian = np.random.default_rng(seed).normal(size=(rows, cols))
    s = np.linalg.svd(jacobian, compute_uv=False)
    damped, _ = inverses(jacobian, Damping(threshold=0.5 * s[-1] / s[0], maximum=0.1))
    assert np.allclose(damped, np.linalg.pinv(jacobian), atol=1e-10)


def test_damping_bounds_the_step_at_a_singularity():
    jacobian = np.array([[1.0, 0.0, 0.0], [0.0, 1e-9, 0.0]])
    exact = np.linalg.pinv(jacobian) @ np.array([0.0, 1.0])
    damped = pseudo_inverse_step(jacobian, np.array([0.0, 1.0]))
    assert np.linalg.norm(exact) > 1e8
    assert np.linalg.norm(damped) < 1.0


def test_limited_step_stops_joints_on_their_bounds_and_lets_the_others_compensate():
    jacobian = np.array([[1.0, 1.0, 1.0]])
    theta = np.zeros(3)
    limits = np.array([[-0.1, 0.1], [-1.0, 1.0], [-1.0, 1.0]])
    step = limited_step(jacobian, np.array([1.5]), None, theta, limits)
    assert np.all(theta + step >= limits[:, 0] - 1e-15) and np.all(theta + step <= limits[:, 1] + 1e-15)
    assert step[0] == pytest.approx(0.1)
    assert jacobian @ step == pytest.approx([1.5])


def seven_joint_chain():
    axes = [(0, 0, 1), (0, 1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1), (0, 1, 0), (0, 0, 1)]
    links = [0.0, 0.3, 0.0, 0.3, 0.0, 0.25, 0.0]
    nodes, parent = [], None
    for k, (axis, length) in enumerate(zip(axes, links)):
        nodes.append(Node(f"j{k}", NodeType.JOINT, parent, (0, 0, length), axis, ROTATIONAL, (-2.9, 2.9)))
        parent = f"j{k}"
    nodes.append(Node("tip", NodeType.NEUTRAL, parent, (0, 0, 0.1)))
    return Hierarchy(nodes)


def test_solver_reaches_random_reachable_targets_inside_the_limits():
    h = seven_joint_chain()
    chain = Chain(h, "j0", ["tip"])
    rng = np.random.default_rng(7)
    wanted = rng.uniform(-2.9, 2.9, size=(30, 7))
    targets = positions(h, wanted, ["tip"])[:, 0]
    for target in targets:
        found = solve(chain, target[None], np.zeros(7), tolerance=1e-6)
        assert found.reached
        assert np.linalg.norm(positions(h, found.values[None], ["tip"])[0, 0] - target) < 1e-6
        assert np.all(found.values >= -2.9) and np.all(found.values <= 2.9)


def test_solver_reaches_a_position_and_an_orientation_together():
    h = seven_joint_chain()
    chain = Chain(h, "j0", ["tip"])
    goal = np.array([0.4, -0.6, 0.9, 1.2, 0.3, -0.8, 0.5])
    pose = chain.pose(goal)
    found = solve(chain, chain.effector_positions(pose), np.zeros(7) + 0.1,
                  orientations=[chain.effector_rotations(pose)[0]], iterations=200)
    assert found.reached
    reached = chain.pose(found.values)
    assert np.allclose(chain.effector_positions(reached), chain.effector_positions(pose), atol=1e-6)
    assert np.allclose(chain.effector_rotations(reached), chain.effector_rotations(pose), atol=1e-6)


def test_stacked_effectors_of_a_leg_reach_heel_and_toe_targets(humanoid):
    chain = Chain(humanoid, "l_hip", ["l_heel", "l_toe_tip"])
    rotations, translations = forward_transforms(humanoid, np.zeros((1, len(humanoid.dofs))))
    base = chain.base_transforms(rotations, translations)
    goal = np.radians([20, 5, 3, 30, -10, 4, 10])
    targets = chain.effector_positions(chain.pose(goal, base[0][0], base[1][0]))
    found = solve(chain, targets, np.zeros(chain.size), base=(base[0][0], base[1][0]))
    assert found.reached
    assert np.all(found.values >= chain.limits[:, 0]) and np.all(found.values <= chain.limits[:, 1])


def test_a_step_with_every_joint_on_its_bound_is_zero_and_quiet(capfd):
    jacobian = np.array([[1.0, 0.5], [0.0, 1.0], [0.2, 0.0]])
    limits = np.array([[-0.1, 0.1], [-0.2, 0.2]])
    theta = np.array([0.1, 0.2])
    step = limited_step(jacobian, np.array([1.0, 1.0, 1.0]), None, theta, limits)
    assert np.allclose(step, 0.0)
    assert capfd.readouterr().err == ""


@settings(max_examples=60, deadline=None)
@given(chains(), st.integers(0, 2**32 - 1))
def test_null_space_of_a_chain_jacobian_leaves_the_effectors_still(case, seed):
    h, chain, values = case
    theta = values[chain.dofs]
    linear, angular = chain.jacobian(chain.pose(theta), orientation=True)
    jacobian = np.concatenate([linear.reshape(-1, theta.size), angular.reshape(-1, theta.size)])
    dz = np.random.default_rng(seed).normal(size=theta.size)
    _, projector = inverses(jacobian)
    scale = max(1.0, np.abs(jacobian).max())
    assert np.allclose(jacobian @ (projector @ dz), 0.0, atol=1e-9 * scale * np.abs(dz).max())


def test_a_nan_target_leaves_that_effector_free(humanoid):
    chain = Chain(humanoid, "l_hip", ["l_heel", "l_toe_tip"])
    rotations, translations = forward_transforms(humanoid, np.zeros((1, len(humanoid.dofs))))
    base = (rotations[0, chain.base], translations[0, chain.base])
    heel = chain.effector_positions(chain.pose(np.radians([25, 0, 0, 40, -15, 0, 0]), *base))[0]
    found = solve(chain, [heel, [np.nan] * 3], np.zeros(chain.size), base=base)
    reached = chain.effector_positions(chain.pose(found.values, *base))
    assert found.reached and np.linalg.norm(reached[0] - heel) < 1e-6
    assert found.values[-1] == 0.0  # the toe joint moves only the toe, which is free: minimum norm leaves it


def test_a_secondary_task_shapes_the_posture_without_spoiling_the_reach():
    h = seven_joint_chain()
    chain = Chain(h, "j0", ["tip"])
    goal = np.array([0.3, 0.8, -0.2, 1.1, 0.4, 0.6, 0.0])
    target = chain.effector_positions(chain.pose(goal))
    start = np.full(7, 0.05)
    plain = solve(chain, target, start)
    preferred = 1.0  # for the base's turn, which the plain solution leaves near -0.16

    def toward(theta):
        wish = np.zeros(7)
        wish[0] = 0.5 * (preferred - theta[0])
        return wish

    shaped = solve(chain, target, start, secondary=toward, iterations=300, tolerance=1e-7)
    assert plain.reached and shaped.reached
    assert abs(shaped.values[0] - preferred) < abs(plain.values[0] - preferred) - 0.1
