"""Hierarchy arrays, batched forward kinematics and the motion root."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackcore import kinematics
from trackcore.errors import EditError, HierarchyError
from trackcore.hierarchy import ROTATIONAL, TRANSLATIONAL, Hierarchy, Node, NodeType
from trackcore.rotations import cross_matrices

from kinematics_helpers import values_for, world_by_products


@st.composite
def figures(draw):
    """A random tree of NEUTRAL, JOINT (cardinal or oblique axes) and FREE nodes."""
    count = draw(st.integers(2, 14))
    nodes = []
    for i in range(count):
        parent = None if i == 0 else nodes[draw(st.integers(0, i - 1))].name
        offset = tuple(draw(st.lists(st.floats(-2, 2), min_size=3, max_size=3)))
        kind = draw(st.sampled_from(["neutral", "rot", "rot", "oblique", "trans", "free"]))
        if kind == "neutral":
            nodes.append(Node(f"n{i}", NodeType.NEUTRAL, parent, offset))
        elif kind == "free":
            angle = draw(st.floats(-3, 3))
            c, s = np.cos(angle), np.sin(angle)
            rest = np.array([[c, 0, s, 0.1], [0, 1, 0, 0.2], [-s, 0, c, 0.3], [0, 0, 0, 1.0]])
            nodes.append(Node(f"n{i}", NodeType.FREE, parent, offset, transform=rest))
        else:
            if kind == "oblique":
                axis = tuple(draw(st.lists(st.floats(0.1, 1), min_size=3, max_size=3)))
            else:
                axis = tuple(np.eye(3)[draw(st.integers(0, 2))] * draw(st.sampled_from([1, -1])))
            nodes.append(Node(f"n{i}", NodeType.JOINT, parent, offset, axis=axis,
                              kind=TRANSLATIONAL if kind == "trans" else ROTATIONAL))
    figure = Hierarchy(nodes)
    return figure, draw(values_for(figure, draw(st.integers(1, 4))))


def rodrigues(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


@given(figures())
@settings(max_examples=120, deadline=None)
def test_forward_equals_the_product_of_local_matrices(data):
    figure, values = data
    assert np.allclose(kinematics.forward(figure, values), world_by_products(figure, values), atol=1e-9)


@given(figures())
@settings(max_examples=60, deadline=None)
def test_local_rotation_of_a_joint_is_the_rotation_about_its_axis(data):
    figure, values = data
    local = kinematics.local_matrices(figure, values)
    for node, column in zip(figure.node_of_dof, range(len(figure.dofs))):
        if not figure.translational[node]:
            expected = rodrigues(figure.axis[node], values[0, column])
            assert np.allclose(local[0, node, :3, :3], expected, atol=1e-12)
        else:
            shift = figure.offset[node] + values[0, column] * figure.axis[node]
            assert np.allclose(local[0, node, :3, 3], shift, atol=1e-12)


@given(figures())
@settings(max_examples=60, deadline=None)
def test_the_dof_map_rotational_mask_and_axes_are_compiled_once_from_the_nodes(data):
    figure, _ = data
    assert list(figure.dof_position) == figure.dofs
    assert figure.dof_index(figure.dofs[::-1]).tolist() == list(range(len(figure.dofs)))[::-1]
    for column, name in enumerate(figure.dofs):
        rotational = figure.node(name).kind == ROTATIONAL
        assert figure.dof_position[name] == column and figure.rotational[column] == rotational
        assert figure.is_rotational(name) == rotational
    assert not figure.is_rotational("not a dof")
    assert not any(figure.is_rotational(n.name) for n in figure.nodes if n.type != NodeType.JOINT)
    assert np.array_equal(figure.rest_pose, np.zeros(len(figure.dofs)))
    for i in np.flatnonzero(figure.type == NodeType.JOINT):
        axis = figure.axis[i]
        if figure.cardinal[i]:
            assert axis[figure.axis_index[i]] == figure.axis_sign[i] and np.count_nonzero(axis) == 1
        else:
            assert np.count_nonzero(axis) > 1


@given(st.lists(st.floats(-5, 5), min_size=6, max_size=6))
def test_cross_matrices_are_the_cross_product(numbers):
    a, v = np.array(numbers[:3]), np.array(numbers[3:])
    assert np.allclose(cross_matrices(a[None])[0] @ v, np.cross(a, v), atol=1e-9)


@given(figures(), st.data())
@settings(max_examples=120, deadline=None)
def test_any_motion_root_held_where_it_is_keeps_the_pose(data, pick):
    figure, values = data
    world = kinematics.forward(figure, values)
    node = pick.draw(st.integers(0, len(figure) - 1))
    rooted = kinematics.forward(figure, values, root=kinematics.MotionRoot(node, world[:, node]))
    assert np.allclose(rooted, world, atol=1e-9)


def test_motion_root_holds_its_node_and_moves_the_rest():
    leg = Hierarchy([
        Node("pelvis", NodeType.NEUTRAL, None, (0, 1, 0)),
        Node("hip", NodeType.JOINT, "pelvis", axis=(1, 0, 0), kind=ROTATIONAL),
        Node("foot", NodeType.NEUTRAL, "hip", (0, -1, 0)),
    ])
    foot = leg.index("foot")
    root = kinematics.MotionRoot(foot, np.eye(4))  # the foot held at the origin
    swung = kinematics.forward(leg, [[np.pi / 2]], root=root)[0]
    assert np.allclose(swung[foot], np.eye(4))
    # the pelvis now hangs from the foot: one leg length above it, turned back by the hip angle
    pelvis = swung[leg.index("pelvis")]
    assert np.allclose(pelvis[:3, 3], [0, 1, 0], atol=1e-12)
    assert np.allclose(pelvis[:3, :3], rodrigues((1, 0, 0), -np.pi / 2), atol=1e-12)
    free = kinematics.forward(leg, [[np.pi / 2]])[0]
    assert np.allclose(free[foot, :3, 3], [0, 1, -1], atol=1e-12)


def biped():
    nodes = [Node("pelvis", NodeType.NEUTRAL, None, (0, 1.0, 0))]
    for side, x in (("l", 0.1), ("r", -0.1)):
        nodes += [Node(f"{side}_hip", NodeType.NEUTRAL, "pelvis", (x, 0, 0)),
                  Node(f"{side}_hip.flexion", NodeType.JOINT, f"{side}_hip", axis=(-1, 0, 0), kind=ROTATIONAL),
                  Node(f"{side}_knee", NodeType.NEUTRAL, f"{side}_hip.flexion", (0, -0.5, 0)),
                  Node(f"{side}_knee.flexion", NodeType.JOINT, f"{side}_knee", axis=(1, 0, 0), kind=ROTATIONAL),
                  Node(f"{side}_ankle", NodeType.NEUTRAL, f"{side}_knee.flexion", (0, -0.5, 0)),
                  Node(f"{side}_ankle.flexion", NodeType.JOINT, f"{side}_ankle", axis=(1, 0, 0), kind=ROTATIONAL),
                  Node(f"{side}_foot", NodeType.NEUTRAL, f"{side}_ankle.flexion", (0, -0.05, 0))]
    return Hierarchy(nodes)


def test_walking_with_the_root_switched_at_every_support_change_has_no_jump():
    figure = biped()
    rate, period = 200.0, 1.0
    t = np.arange(int(3 * period * rate)) / rate
    swing = 0.4 * np.sin(2 * np.pi * t / period)
    values = np.zeros((t.size, len(figure.dofs)))
    # hip flexion swings the legs; the ankle keeps each foot flat on the floor
    values[:, figure.dof_index(["l_hip.flexion", "l_ankle.flexion"])] = swing[:, None]
    values[:, figure.dof_index(["r_hip.flexion", "r_ankle.flexion"])] = -swing[:, None]
    # the stance foot is the one behind the body: the left while its hip extends
    left_stance = np.cos(2 * np.pi * t / period) < 0
    changes = [(int(f), "l_foot" if left_stance[f] else "r_foot")
               for f in np.nonzero(np.diff(left_stance.astype(int)) != 0)[0] + 1]
    changes = [(0, "l_foot" if left_stance[0] else "r_foot")] + changes
    world = kinematics.forward_with_root_changes(figure, values, changes)
    positions = world[:, :, :3, 3]
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=2).max(axis=1)
    switch_frames = np.array([f for f, _ in changes[1:]])
    assert switch_frames.size >= 4
    # no jump: a step across a root change is no larger than the largest ordinary step
    ordinary = np.delete(steps, np.concatenate([switch_frames - 1, switch_frames]))
    assert steps[switch_frames - 1].max() <= ordinary.max() * 1.01
    # the stance foot does not move while it is the root
    bounds = [f for f, _ in changes] + [t.size]
    for (start, name), end in zip(changes, bounds[1:]):
        held = positions[start:end, figure.index(name)]
        assert np.abs(held - held[0]).max() < 1e-12
    # and the figure walks forward (+z) instead of swinging in place
    assert positions[-1, figure.index("pelvis"), 2] > 1.0


def test_node_matrices_are_functions_of_the_skeleton_and_values():
    figure = biped()
    pose = np.array([[0.3, -0.4, 0.2, 0.1, 0.5, -0.2]])
    knee = figure.index("l_knee.flexion")
    parent, foot, pelvis = figure.parent[knee], figure.index("r_foot"), figure.index("pelvis")
    local, world = kinematics.local_matrices(figure, pose)[0], kinematics.forward(figure, pose)[0]
    assert np.allclose(local[knee] @ kinematics.rigid_inverse(local[knee]), np.eye(4))
    assert np.allclose(world[parent] @ local[knee], world[knee])
    assert np.allclose(world[knee] @ kinematics.rigid_inverse(world[knee]), np.eye(4))
    moved = np.array([[0.3, -0.4, 0.2, 0.6, 0.5, -0.2]])  # the right hip moves
    rooted = kinematics.forward(figure, moved, root=kinematics.MotionRoot(foot, world[foot]))[0]
    assert np.allclose(rooted[foot], world[foot]) and not np.allclose(rooted[pelvis], world[pelvis])


def test_the_skeleton_is_a_plain_compiled_structure():
    figure = biped()
    assert not hasattr(figure, "pose") and not hasattr(figure, "motion_root")
    for array in (figure.parent, figure.axis, figure.offset, figure.rest, figure.translational,
                  figure.dof_of_node, figure.node_of_dof, figure.rotational, figure.rest_pose, figure.limits):
        with pytest.raises(ValueError):
            array[0] = 0
    for listed in (figure.dofs, figure.nodes, figure.groups):
        with pytest.raises(TypeError):
            listed.append("one more")
    with pytest.raises(TypeError):
        figure.meta["height"] = 2.0
    with pytest.raises(EditError, match="hierarchy meta\\['live'\\]: a Hierarchy is not plain data"):
        Hierarchy(figure.nodes, meta={"live": figure})


def test_positions_of_chosen_nodes_are_their_world_translations():
    figure = biped()
    values = np.random.default_rng(0).normal(size=(5, 6))
    world = kinematics.forward(figure, values)
    chosen = kinematics.positions(figure, values, nodes=["l_foot", "pelvis"])
    assert np.allclose(chosen, world[:, [figure.index("l_foot"), figure.index("pelvis")]][..., :3, 3])


@pytest.mark.parametrize("nodes, message", [
    ([Node("a"), Node("a")], "duplicate"),
    ([Node("a", parent="b")], "parent"),
    ([Node("a"), Node("j", NodeType.JOINT, "a", axis=(0, 0, 0), kind=ROTATIONAL)], "axis"),
    ([Node("a"), Node("j", NodeType.JOINT, "a", axis=(1, 0, 0), kind="spiral")], "kind"),
    ([Node("a"), Node("j", NodeType.JOINT, "a", axis=(1, 0, 0), kind=ROTATIONAL, limits=(1, -1))], "reversed"),
])
def test_ill_formed_hierarchies_are_refused(nodes, message):
    with pytest.raises(HierarchyError, match=message):
        Hierarchy(nodes)


def test_hierarchy_round_trips_through_plain_data():
    figure = biped()
    again = Hierarchy.from_dict(figure.to_dict())
    assert again.dofs == figure.dofs and again.layout() == figure.layout()
    values = np.random.default_rng(1).normal(size=(3, 6))
    assert np.array_equal(kinematics.forward(again, values), kinematics.forward(figure, values))
    with pytest.raises(HierarchyError):
        Hierarchy.from_dict({"nodes": [{"name": "x", "type": "BOGUS"}]})


def test_figure_and_camera_nodes_are_validated_and_carried():
    from trackcore.hierarchy import projection_matrix
    mesh = {"vertices": np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float), "faces": np.array([[0, 1, 2]])}
    nodes = [Node("base"), Node("skin", NodeType.FIGURE, "base", mesh=mesh),
             Node("eye", NodeType.CAMERA, "base", (0, 1, 5), camera={"projection": "perspective", "fov": 60})]
    figure = Hierarchy(nodes)
    again = Hierarchy.from_dict(figure.to_dict())
    assert np.array_equal(again.node("skin").mesh["faces"], mesh["faces"])
    assert again.node("eye").camera["fov"] == 60
    # a point on the camera's axis projects to the centre; the near plane maps to depth -1
    project = projection_matrix({"projection": "perspective", "fov": 90, "near": 1, "far": 10})
    clip = project @ [0, 0, -1, 1]
    assert np.allclose(clip[:3] / clip[3], [0, 0, -1])
    parallel = projection_matrix({"projection": "parallel", "height": 4, "near": 1, "far": 3})
    assert np.allclose(parallel @ [2, 2, -3, 1], [1, 1, 1, 1])
    bad = dict(mesh, faces=np.array([[0, 1, 7]]))
    with pytest.raises(HierarchyError, match="vertex"):
        Hierarchy([Node("base"), Node("skin", NodeType.FIGURE, "base", mesh=bad)])
    with pytest.raises(HierarchyError, match="perspective or parallel"):
        Hierarchy([Node("eye", NodeType.CAMERA, camera={"projection": "fisheye"})])
    with pytest.raises(HierarchyError, match="rigid"):
        Hierarchy([Node("t", NodeType.FREE, transform=np.diag([2.0, 1, 1, 1]))])
