"""The Coach-Trainee correction on a small leg, and `track correct`."""

import json

import numpy as np
import pytest

from trackcore import formats
from trackcore.cli import main
from hypothesis import given, settings
from hypothesis import strategies as st

from trackcore.constraints import Sphere, floor, in_transition
from trackcore.correct import coach_trainee, correct, deviations
from trackcore.errors import EditError, HierarchyError, ParameterError
from trackcore.hierarchy import ROTATIONAL, TRANSLATIONAL, Group, Hierarchy, Node, NodeType
from trackcore.jumps import boundary_frames, boundary_jumps, crossing_speed, velocity_jumps
from trackcore.kinematics import positions
from trackcore.sequence import Motion, Sequence


def leg():
    """A pelvis sliding up and down, a hip and a knee swinging about X, a foot tip below."""
    nodes = [
        Node("pelvis", NodeType.NEUTRAL, None, (0, 1.0, 0)),
        Node("pelvis.ty", NodeType.JOINT, "pelvis", axis=(0, 1, 0), kind=TRANSLATIONAL),
        Node("hip", NodeType.NEUTRAL, "pelvis.ty", (0.1, 0, 0)),
        Node("hip.flexion", NodeType.JOINT, "hip", axis=(1, 0, 0), kind=ROTATIONAL, limits=(-2.0, 2.0)),
        Node("knee", NodeType.NEUTRAL, "hip.flexion", (0, -0.5, 0)),
        Node("knee.flexion", NodeType.JOINT, "knee", axis=(1, 0, 0), kind=ROTATIONAL, limits=(-0.1, 2.5)),
        Node("tip", NodeType.NEUTRAL, "knee.flexion", (0, -0.45, 0)),
    ]
    groups = [Group("pelvis", [0, 1], 1), Group("hip", [2, 3], 3), Group("knee", [4, 5], 5)]
    return Hierarchy(nodes, groups)


def bobbing(rate=100.0, seconds=3.0):
    """The pelvis bobs so the straight-ish leg's tip dips 4 cm below y = 0.05 once a second."""
    times = np.arange(int(seconds * rate) + 1) / rate
    ty = -0.02 + 0.05 * np.cos(2 * np.pi * times)
    hip = 0.2 * np.sin(2 * np.pi * times)
    knee = 0.3 + 0.1 * np.sin(2 * np.pi * times)
    return Sequence.from_frames(times, ["pelvis.ty", "hip.flexion", "knee.flexion"],
                                np.column_stack([ty, hip, knee]), rate=rate)


def test_no_penetration_and_coach_elsewhere():
    h, seq = leg(), bobbing()
    result = coach_trainee(seq, h, [floor(0.05, 0.02)], ["tip"])
    assert result.coach_distance.min() < -0.02
    assert result.trainee_distance.min() > -1e-4
    quiet = result.lift[:, 0] == 0
    assert quiet.sum() > 50
    assert np.array_equal(result.trainee[quiet], result.coach[quiet])
    assert np.abs(result.trainee - result.coach).max() > 0.05


def test_the_recorded_sequence_holds_trainee_values_and_velocities():
    h, seq = leg(), bobbing()
    result = coach_trainee(seq, h, [floor(0.05, 0.02)], ["tip"])
    out = result.sequence
    assert out.names == seq.names
    trainee = out.sample(result.times, result.dofs)
    assert np.allclose(trainee, result.trainee)
    slopes = np.column_stack([out.channels[n].slopes for n in result.dofs])
    assert np.allclose(slopes, np.gradient(result.trainee, result.times, axis=0))
    # the pelvis is not on the chain: it is the coach's, untouched
    assert np.allclose(out.sample(result.times, ["pelvis.ty"]), seq.sample(result.times, ["pelvis.ty"]))


def test_hard_switching_also_keeps_the_tip_above_and_the_zone_starts_earlier():
    h, seq = leg(), bobbing()
    hard = coach_trainee(seq, h, [floor(0.05)], ["tip"])
    soft = coach_trainee(seq, h, [floor(0.05, 0.02)], ["tip"])
    assert hard.trainee_distance.min() > -1e-4
    assert (soft.lift > 0).sum() > (hard.lift > 0).sum()


def test_at_100_hz_a_smooth_coach_keeps_its_smoothness_through_the_zone():
    """Hard switching stops the tip at once: a velocity jump where the coach crosses the floor.
    With a 4 cm zone the trainee's joint velocities change 10x less there."""
    h, seq = leg(), bobbing()

    def boundary_jump(thickness):
        result = coach_trainee(seq, h, [floor(0.05, thickness)], ["tip"])
        return velocity_jumps(result.times, result.trainee)[boundary_frames(result.coach_distance)].max()

    coach_jump = velocity_jumps(seq.times, seq.sample(seq.times, ["hip.flexion", "knee.flexion"])).max()
    assert boundary_jump(0.0) > 20 * coach_jump
    assert boundary_jump(0.0) >= 10 * boundary_jump(0.04)


def test_anticipating_the_tip_makes_its_velocity_jump_10x_smaller_than_hard_switching_at_100_hz():
    """With a 2 cm zone and a 0.2 s lookahead the tip is eased up before it reaches the zone; the
    trainee is the coach exactly wherever the tip is not lifted, and never below the floor."""
    h, seq = leg(), bobbing()
    hard = coach_trainee(seq, h, [floor(0.05)], ["tip"])
    eased = coach_trainee(seq, h, [floor(0.05, 0.02)], ["tip"], lookahead=0.2)
    assert boundary_jumps(hard)["correction"] >= 10 * boundary_jumps(eased)["correction"]
    assert eased.trainee_distance.min() > -1e-4
    free = eased.lift[:, 0] == 0
    assert free.sum() > 30 and np.array_equal(eased.trainee[free], eased.coach[free])
    assert (eased.lift[:, 0] > 0)[eased.coach_distance[:, 0] > 0.02].any()  # lifted before the zone
    assert eased.sequence.meta["correction"]["lookahead_s"] == 0.2


def test_a_lookahead_shorter_than_a_frame_is_refused():
    h, seq = leg(), bobbing()
    with pytest.raises(ParameterError, match="shorter than a frame"):
        coach_trainee(seq, h, [floor(0.05)], ["tip"], lookahead=0.004)
    with pytest.raises(ParameterError, match="lookahead"):
        coach_trainee(seq, h, [floor(0.05)], ["tip"], lookahead=-1)


def test_crossing_speed_is_the_coach_speed_through_the_boundary():
    h = leg()
    times = np.arange(101) / 100.0
    ty = 0.1 - 0.3 * times  # the whole leg sinks at 0.3 m/s, the tip through y = 0.05 at t = 0.5 s
    values = np.column_stack([ty, np.zeros_like(times), np.zeros_like(times)])
    seq = Sequence.from_frames(times, ["pelvis.ty", "hip.flexion", "knee.flexion"], values, rate=100)
    result = coach_trainee(seq, h, [floor(0.05, 0.02)], ["tip"])
    assert crossing_speed(result) == pytest.approx(0.3, rel=1e-9)


def test_boundary_jumps_are_measured_per_chain_at_its_own_events():
    """The correction's jump is the trainee's minus the coach's; every frame of the zone's passage counts."""
    h, seq = leg(), bobbing()
    result = coach_trainee(seq, h, [floor(0.05, 0.04)], ["tip"])
    expected = in_transition(result.coach_distance, 0.04)
    assert (result.transition <= expected).all()  # lifted, not yet on the boundary: inside the zone's passage
    assert result.transition.sum() >= 0.9 * expected.sum()
    assert expected.any() and not expected.all()
    near = boundary_frames(result.coach_distance, 2, result.transition)
    assert set(np.nonzero(expected[:, 0])[0]) <= set(near)
    assert near.size > boundary_frames(result.coach_distance).size  # the zone is met before the floor
    jumps = boundary_jumps(result)
    assert jumps["trainee"] == pytest.approx(velocity_jumps(result.times, result.trainee)[near].max())
    assert jumps["correction"] == pytest.approx(
        velocity_jumps(result.times, result.trainee - result.coach)[near].max())
    assert jumps["coach"] == pytest.approx(velocity_jumps(result.times, result.coach)[near].max())
    hard = coach_trainee(seq, h, [floor(0.05)], ["tip"])
    assert not hard.transition.any()  # hard switching has no passage: only the crossings count


def test_velocity_jumps_show_a_velocity_step_whole_at_its_frame():
    times = np.arange(11) / 10.0
    values = np.column_stack([np.where(times < 0.4, 0.0, 2.0 * (times - 0.4)), 0.5 * times])  # a kink at frame 4
    jumps = velocity_jumps(times, values)
    assert jumps.shape == (11,)
    assert jumps[4] == pytest.approx(2.0)
    assert np.allclose(np.delete(jumps, 4), 0.0, atol=1e-12)


def test_tracks_back_at_the_step_limit_once_the_constraint_vanishes():
    h = leg()
    times = np.arange(201) / 100.0
    ty = np.where(times < 1.0, -0.12, 0.3)  # deep in the floor, then at once far above it
    values = np.column_stack([ty, np.full_like(times, 0.1), np.full_like(times, 0.2)])
    seq = Sequence.from_frames(times, ["pelvis.ty", "hip.flexion", "knee.flexion"], values, rate=100)
    result = coach_trainee(seq, h, [floor(0.05)], ["tip"], max_step=0.05)
    deviation = np.linalg.norm(result.trainee - result.coach, axis=1)
    assert result.trainee_distance[:100].min() > -1e-4
    after = deviation[100:]
    assert after[0] > 0.2  # the trainee was far from the coach when the constraint vanished
    closing = after[after > 1e-12]
    assert np.allclose(-np.diff(np.concatenate([[deviation[99]], closing])), 0.05, atol=1e-9)
    assert np.all(after[closing.size:] == 0.0)


def test_correcting_again_keeps_the_correction():
    h, seq = leg(), bobbing()
    first = correct(seq, h, [floor(0.05, 0.02)], ["tip"])
    again = coach_trainee(first, h, [floor(0.05, 0.02)], ["tip"])
    assert again.summary()["before"]["violating_frames"] == 0
    assert again.trainee_distance.min() > -1e-4


def test_joint_limits_are_respected():
    h, seq = leg(), bobbing()
    tight = h.limits.copy()
    result = coach_trainee(seq, h, [floor(0.05, 0.02)], ["tip"])
    low = np.minimum(tight[h.dof_index(result.dofs), 0], result.coach.min(axis=0))
    high = np.maximum(tight[h.dof_index(result.dofs), 1], result.coach.max(axis=0))
    assert np.all(result.trainee >= low - 1e-12) and np.all(result.trainee <= high + 1e-12)


def test_an_obstacle_sphere_pushes_the_tip_around_it():
    h, seq = leg(), bobbing()
    tips = positions(h, seq.sample(seq.times, h.dofs), ["tip"])[:, 0]
    ball = Sphere(tips[25], 0.03)
    result = coach_trainee(seq, h, [ball], ["tip"])
    assert result.coach_distance.min() < -0.02
    assert result.trainee_distance.min() > -1e-4


def test_effector_outside_the_chains_is_refused(humanoid):
    seq = Sequence.from_frames([0.0, 0.1], humanoid.dofs, np.zeros((2, len(humanoid.dofs))))
    with pytest.raises(HierarchyError, match="below none"):
        coach_trainee(seq, humanoid, [floor(0.0)], ["l_heel"], chains=["r_hip"])
    with pytest.raises(HierarchyError, match="hangs below"):
        coach_trainee(seq, humanoid, [floor(0.0)], ["l_heel", "l_toe_tip"], chains=["l_hip", "l_toe"])
    with pytest.raises(EditError, match="at least one constraint"):
        coach_trainee(seq, humanoid, [], ["l_heel"])


def test_the_trainee_starts_in_the_coach_pose_and_follows_its_jumps_where_nothing_is_near(bvh_dir, tmp_path,
                                                                                        capsys):
    """cmu_01_01 jumps from its T-pose at frame 0 to the motion at frame 1, by more than --max-step:
    with a floor no foot reaches, the trainee is the coach at every frame, the first included."""
    source, out = bvh_dir / "cmu_01_01.bvh", tmp_path / "cf.trk"
    assert main(["correct", str(source), str(out), "--floor", "-100", "--effectors", "LeftToeBase,RightToeBase",
                 "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["before"]["violating_frames"] == 0
    assert figures["after"]["largest_angle_deviation_rad"] == 0
    assert figures["after"]["largest_angle_deviation_dof"] is None
    coach, trainee = formats.read(source), formats.read(out)
    times = coach.sequence.frame_times()
    names = coach.sequence.names
    values = coach.sequence.sample(times, names)
    assert np.abs(np.diff(values[:2], axis=0)).max() > 0.25  # the coach does jump by more than a step
    assert np.array_equal(trainee.sequence.sample(times, names), values)


def test_a_turn_of_an_euler_angle_is_followed_and_no_deviation(bvh_dir):
    """LeftHip.Zrotation of the mocapbank file wraps from +pi to -pi at frame 287 (a whole turn in
    a frame, the same pose): a correction follows it, far from the floor or on it, and reports no
    false deviation of a turn."""
    motion = formats.read(bvh_dir / "mocapbank_19joint_crlf.bvh")
    h, seq = motion.hierarchy, motion.sequence
    feet = ["LeftAnkle", "LeftAnkle.end", "RightAnkle", "RightAnkle.end"]
    far = coach_trainee(seq, h, [floor(-1000.0)], feet)
    column = far.dofs.index("LeftHip.Zrotation")
    assert abs(far.coach[288, column] - far.coach[287, column]) > 6
    assert np.array_equal(far.trainee, far.coach)
    assert far.summary()["after"]["largest_angle_deviation_rad"] == 0
    near = coach_trainee(seq, h, [floor(2.5, 0.5)], feet)  # the left toe is on it at the turn
    assert near.lift[287, 1] > 0 and near.trainee_distance.min() > -1e-3
    after = near.summary()["after"]
    assert 0 < after["largest_angle_deviation_rad"] < 0.5
    assert np.abs(near.trainee[287:290, column] - near.coach[287:290, column]).max() < 0.5


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=2, max_size=2), st.lists(st.integers(-3, 3), min_size=2, max_size=2))
def test_deviations_of_angles_are_modulo_a_turn_and_of_lengths_not(difference, turns):
    reference = np.array([[0.3, 1.0]])
    rotational = np.array([True, False])
    values = reference + np.array(difference) + 2 * np.pi * np.array(turns)
    measured = deviations(values, reference, rotational)[0]
    assert 0 <= measured[0] <= np.pi + 1e-12
    assert measured[0] == pytest.approx(deviations(reference + np.array(difference), reference, rotational)[0, 0],
                                        abs=1e-9)
    assert measured[1] == pytest.approx(abs(difference[1] + 2 * np.pi * turns[1]))


def write_leg_file(tmp_path):
    path = tmp_path / "leg.trk"
    formats.write(path, Motion(leg(), bobbing(), None, {}))
    return path


@pytest.mark.parametrize("lookahead", ["0", "0.2"])
def test_cli_prints_before_and_after_as_json(tmp_path, capsys, lookahead):
    source = write_leg_file(tmp_path)
    out = tmp_path / "fixed.trk"
    code = main(["correct", str(source), str(out), "--floor", "0.05", "--thickness", "0.02",
                 "--lookahead", lookahead, "--effectors", "tip", "--json"])
    assert code == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["lookahead_s"] == float(lookahead)
    assert figures["before"]["violating_frames"] > 0
    assert figures["after"]["violating_frames"] == 0
    assert figures["after"]["deepest_penetration_units"] < 1e-4 < figures["before"]["deepest_penetration_units"]
    assert figures["after"]["largest_angle_deviation_rad"] > 0
    assert figures["after"]["largest_length_deviation_units"] == 0  # the chain has no translational joint
    written = formats.read(out)
    values = written.sequence.sample(written.sequence.times, written.hierarchy.dofs)
    assert positions(written.hierarchy, values, ["tip"])[:, 0, 1].min() > 0.05 - 1e-4


@pytest.mark.parametrize("options, message", [
    (["--floor", "0", "--effectors", "nowhere"], "no node named"),
    (["--effectors", "tip"], "at least one constraint"),
    (["--sphere", "1,2", "--effectors", "tip"], "expected 4 numbers"),
    (["--floor", "0", "--thickness", "-1", "--effectors", "tip"], "thickness"),
    (["--floor", "0", "--thickness", "inf", "--effectors", "tip"], "--thickness must be a finite number"),
    (["--floor", "0", "--lookahead", "-0.1", "--effectors", "tip"], "--lookahead"),
    (["--floor", "0", "--lookahead", "0.001", "--effectors", "tip"], "shorter than a frame"),
    (["--floor", "0", "--rate", "1e9", "--effectors", "tip"], "frames would take about"),
    (["--floor", "0", "--plots", "x.trk/pictures", "--effectors", "tip"], "--plots"),
])
def test_cli_user_errors_are_one_line_and_exit_2(tmp_path, capsys, options, message):
    source = write_leg_file(tmp_path)
    (tmp_path / "x.trk").touch()  # a file where --plots asks for a folder
    options = [str(tmp_path / o) if o.startswith("x.trk/") else o for o in options]
    code = main(["correct", str(source), str(tmp_path / "y.trk"), *options])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "y.trk").exists()
