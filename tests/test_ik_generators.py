"""The ik (posture design) and coach_trainee generators."""

import numpy as np
import pytest

from trackcore_generators.coach_trainee import CoachTrainee
from trackcore_generators.ik import PostureIK
from trackcore import formats, plugins
from trackcore.constraints import floor
from trackcore.correct import coach_trainee
from trackcore.errors import ParameterError
from trackcore.input import InputEvent
from trackcore.kinematics import positions
from trackcore.sequence import Motion, Sequence, record


def push(axes):
    return {"spaceball": InputEvent("spaceball", "motion", axes=tuple(axes))}


def test_both_generators_are_registered():
    found = plugins.generators()
    assert found["ik"] is PostureIK and found["coach_trainee"] is CoachTrainee


def test_device_moves_the_target_and_the_hand_follows_incrementally(humanoid):
    ik = PostureIK(humanoid, root="r_shoulder", end="r_hand", speed=0.4, max_step=0.05)
    start = ik.target[:3, 3].copy()
    previous = ik.theta.copy()
    for frame in range(50):
        values, _ = ik.step(frame / 100, 0.01, push((1.0, 0.5, 0.0, 0.0, 0.0, 0.0)))
        assert np.linalg.norm(values - previous) <= 0.05 + 1e-12
        previous = values
    assert np.allclose(ik.target[:3, 3] - start, [0.2, 0.1, 0.0])
    for frame in range(100):
        ik.step(0.5 + frame / 100, 0.01, {})
    assert ik.error() < 1e-6
    pose = humanoid.rest_pose.copy()
    pose[humanoid.dof_index(ik.dofs)] = ik.theta
    assert np.allclose(positions(humanoid, pose[None], ["r_hand"])[0, 0], ik.target[:3, 3], atol=1e-6)
    limits = humanoid.limits[humanoid.dof_index(ik.dofs)]
    assert np.all(ik.theta >= limits[:, 0]) and np.all(ik.theta <= limits[:, 1])


def test_each_step_is_the_minimum_norm_variation(humanoid):
    ik = PostureIK(humanoid, max_step=1.0)
    ik.theta = ik.theta + np.array([0.3, 0.4, 0.1, 0.6, 0.1, 0.1])
    ik.target[:3, 3] = ik.chain.effector_positions(ik.chain.pose(ik.theta, *ik.base))[0]
    ik.move((0.01, -0.02, 0.015))
    pose = ik.chain.pose(ik.theta, *ik.base)
    jacobian = ik.chain.jacobian(pose)[0]
    gap = ik.target[:3, 3] - ik.chain.effector_positions(pose)[0]
    before = ik.theta.copy()
    ik.step(0.0, 0.01, {})
    assert np.allclose(ik.theta - before, np.linalg.pinv(jacobian) @ gap, atol=1e-12)


def test_orientation_is_reached_when_asked(humanoid):
    ik = PostureIK(humanoid, orientation=True, max_step=0.2)
    goal = ik.chain.pose(np.array([0.6, 0.3, -0.2, 0.9, 0.2, -0.1]), *ik.base)
    ik.target[:3, :3] = ik.chain.effector_rotations(goal)[0]
    ik.target[:3, 3] = ik.chain.effector_positions(goal)[0]
    for frame in range(200):
        ik.step(frame / 100, 0.01, {})
    pose = ik.chain.pose(ik.theta, *ik.base)
    assert ik.error() < 1e-6
    assert np.allclose(ik.chain.effector_rotations(pose)[0], ik.target[:3, :3], atol=1e-6)


def test_a_wrong_chain_is_a_parameter_error(humanoid):
    with pytest.raises(ParameterError, match="not an ancestor"):
        PostureIK(humanoid, root="l_shoulder", end="r_hand")


def bobbing_walk(humanoid, seconds=1.0):
    times = np.arange(int(seconds * 100) + 1) / 100
    values = np.zeros((times.size, len(humanoid.dofs)))
    values[:, humanoid.dof_index(["pelvis.ty"])[0]] = -0.03 + 0.03 * np.cos(2 * np.pi * times)
    values[:, humanoid.dof_index(["l_knee.flexion"])[0]] = 0.2
    return Sequence.from_frames(times, humanoid.dofs, values, rate=100)


def test_coach_trainee_generator_plays_the_correction(humanoid, tmp_path):
    coach = bobbing_walk(humanoid)
    generator = CoachTrainee(humanoid, sequence=coach, floor=0.0, thickness=0.01)
    played = record(generator, 1.0, 100.0)
    expected = coach_trainee(coach, humanoid, [floor(0.0, 0.01)], ["l_heel", "l_toe_tip", "r_heel", "r_toe_tip"],
                             rate=100.0)
    columns = generator.dofs
    assert np.allclose(played.sample(played.times, columns), expected.sequence.sample(expected.times, columns))
    feet = positions(humanoid, played.sample(played.times, humanoid.dofs), ["l_heel", "r_toe_tip"])
    assert feet[..., 1].min() > -1e-4
    path = tmp_path / "coach.trk"
    formats.write(path, Motion(humanoid, coach, None, {}))
    from_file = CoachTrainee(humanoid, reference=str(path), floor=0.0, thickness=0.01)
    assert np.allclose(from_file.trainee.sample(expected.times, columns),
                       expected.sequence.sample(expected.times, columns))
    with pytest.raises(ParameterError, match="reference"):
        CoachTrainee(humanoid)
