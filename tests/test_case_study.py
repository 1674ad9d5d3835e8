"""The paper's walking example: heel and toe of both legs kept above a floor.

Two inputs: the walking generator's model walk of the built-in humanoid at 1.2 m/s (metres;
the model's C1 curves as they are, the coach of ``track demo``, whose heels reach 1.7 cm and
toes 9.9 cm below y = 0) with the floor at y = -0.01 and a 2 cm zone, and the real walking
file walk01_zxy.bvh (centimetres) with the floor raised to y = 9, which its feet go below by
up to 3 cm, and a 3 cm zone. 1 mm is 0.001 in the first and 0.1 in the second.

Velocity jumps are measured with the velocities of the frame intervals, over the frames
where a constraint comes or goes (``boundary_jumps``). They depend on the sampling: hard
switching is a velocity step, the same at any rate, while the zone's change per frame is an
acceleration times the frame time. At 100 Hz the coach's own change per frame at those
frames is already a quarter to a half of hard switching's jump, and the trainee follows the
coach: the 10x shows at finer sampling of the same input, 400 Hz for the file (resampled)
and 800 Hz for the humanoid (recorded at that rate).
"""

import numpy as np
import pytest

from trackcore import formats
from trackcore.constraints import floor
from trackcore.compress import compress
from trackcore.display import resolve_tolerance
from trackcore.correct import coach_trainee
from trackcore.jumps import boundary_jumps, velocity_jumps
from trackcore.kinematics import positions
from trackcore.plot import plot_correction

HUMANOID_FEET = ["l_heel", "l_toe_tip", "r_heel", "r_toe_tip"]
BVH_FEET = ["LeftFoot", "LeftFoot.end", "RightFoot", "RightFoot.end"]
HUMANOID_FLOOR, HUMANOID_ZONE = -0.01, 0.02
LOOKAHEAD = 0.2  # s
BVH_ZONE = 2.0  # cm: the "at most 2 cm"


def model_walk(humanoid, rate):
    """Three seconds of the model walk, sampled at ``rate``."""
    from trackcore.generator import create
    from trackcore.sequence import record

    return record(create("walking", humanoid, {"feet": "model", "speed": 1.2}), 3.0, rate)


@pytest.fixture(scope="module")
def humanoid_walk(humanoid):
    return humanoid, model_walk(humanoid, 100.0)


@pytest.fixture(scope="module")
def bvh_walk(bvh_dir):
    motion = formats.read(bvh_dir / "walk01_zxy.bvh")
    return motion.hierarchy, motion.sequence


@pytest.fixture(scope="module")
def cases(humanoid_walk, bvh_walk):
    h1, walk = humanoid_walk
    h2, mocap = bvh_walk
    return {
        "humanoid": (h1, coach_trainee(walk, h1, [floor(HUMANOID_FLOOR, HUMANOID_ZONE)], HUMANOID_FEET), 0.001,
                     HUMANOID_FLOOR),
        "bvh": (h2, coach_trainee(mocap, h2, [floor(9.0, 3.0)], BVH_FEET, rate=100.0), 0.1, 9.0),
    }


@pytest.mark.parametrize("name", ["humanoid", "bvh"])
def test_no_effector_below_the_floor_by_more_than_a_millimetre(cases, name):
    h, result, millimetre, _ = cases[name]
    assert result.coach_distance.min() < -5 * millimetre  # the input does go through the floor
    assert result.trainee_distance.min() > -millimetre
    summary = result.summary()
    assert summary["before"]["violating_frames"] > 0 and summary["after"]["violating_frames"] == 0


@pytest.mark.parametrize("name", ["humanoid", "bvh"])
def test_trainee_is_the_coach_wherever_no_constraint_or_zone_is_active(cases, name):
    h, result, _, _ = cases[name]
    for root, members in result.chains.items():
        feet = [result.effectors.index(m) for m in members]
        joints = [result.dofs.index(h.dofs[d]) for d in h.chain_dofs(root, members[0])]
        quiet = (result.lift[:, feet] == 0).all(axis=1)
        assert quiet.sum() >= 10, f"{root}: too few frames free of the floor to check"
        assert np.array_equal(result.trainee[quiet][:, joints], result.coach[quiet][:, joints])
        assert np.abs(result.trainee[:, joints] - result.coach[:, joints]).max() > 0.01
        # and it is back on the coach at the first free frame after every contact
        released = np.nonzero(~quiet[:-1] & quiet[1:])[0] + 1
        assert released.size >= 1
        assert np.array_equal(result.trainee[released][:, joints], result.coach[released][:, joints])


def test_with_no_floor_near_the_humanoid_trainee_is_its_coach_from_the_first_frame(humanoid_walk):
    h, walk = humanoid_walk
    for lookahead in (0.0, LOOKAHEAD):
        result = coach_trainee(walk, h, [floor(-1.0, HUMANOID_ZONE)], HUMANOID_FEET, lookahead=lookahead)
        assert not result.lift.any()
        assert np.array_equal(result.trainee, result.coach)


def test_the_trainee_path_is_the_coach_path_outside_the_zone(cases):
    h, result, _, level = cases["bvh"]
    far = result.coach_distance > 3.0 + 1e-9
    values = result.sequence.sample(result.times, h.dofs)
    trainee_feet = positions(h, values, result.effectors)
    coach_values = values.copy()
    coach_values[:, h.dof_index(result.dofs)] = result.coach
    coach_feet = positions(h, coach_values, result.effectors)
    chain_quiet = np.ones_like(far)
    for members in result.chains.values():
        feet = [result.effectors.index(m) for m in members]
        chain_quiet[:, feet] = (result.lift[:, feet] == 0).all(axis=1, keepdims=True)
    assert np.abs(trainee_feet - coach_feet)[chain_quiet].max() < 1e-9
    assert (trainee_feet[..., 1] - level).min() > -0.1


def jumps(hierarchy, sequence, level, thickness, effectors, rate=None):
    """The boundary jumps of the correction with ``thickness`` and with hard switching."""
    zone, hard = (boundary_jumps(coach_trainee(sequence, hierarchy, [floor(level, width)], effectors, rate=rate))
                  for width in (thickness, 0.0))
    return zone, hard


def test_on_the_file_the_zone_makes_the_velocity_jump_10x_smaller(bvh_walk):
    """Hard switching is a velocity step: its jump stays as the sampling gets finer; the
    zone's is a bounded acceleration: its jump shrinks with the frame time. At 400 Hz (the
    input resampled) the zone's jump is 10x smaller, in the trainee's joint velocities and
    in the correction's (trainee - coach)."""
    h, mocap = bvh_walk
    measured = {rate: jumps(h, mocap, 9.0, 3.0, BVH_FEET, rate) for rate in (200.0, 400.0)}
    zone = {rate: z["trainee"] for rate, (z, _) in measured.items()}
    hard = {rate: d["trainee"] for rate, (_, d) in measured.items()}
    assert hard[400.0] > 0.8 * hard[200.0]
    assert zone[400.0] < 0.65 * zone[200.0]
    z, d = measured[400.0]
    assert d["trainee"] >= 10 * z["trainee"]
    assert d["correction"] >= 10 * z["correction"]


def test_on_the_humanoid_the_zone_makes_the_velocity_jump_10x_smaller(humanoid, cases):
    """The model walk's toes cross the floor at about 1.4 m/s. At 100 Hz the coach's own
    velocity changes at the boundary frames are already near half of hard switching's jump,
    so no zone could make the trainee's 10x smaller; recorded at 800 Hz, the same walk's is."""
    coarse = jumps(humanoid, model_walk(humanoid, 100.0), HUMANOID_FLOOR, HUMANOID_ZONE, HUMANOID_FEET)
    assert coarse[0]["coach"] > 0.4 * coarse[1]["trainee"]
    measured = {rate: jumps(humanoid, model_walk(humanoid, rate), HUMANOID_FLOOR, HUMANOID_ZONE, HUMANOID_FEET)
                for rate in (400.0, 800.0)}
    assert measured[800.0][1]["trainee"] > 0.8 * measured[400.0][1]["trainee"]
    assert measured[800.0][0]["trainee"] < 0.65 * measured[400.0][0]["trainee"]
    zone, hard = measured[800.0]
    assert hard["trainee"] >= 10 * zone["trainee"]
    assert hard["correction"] >= 10 * zone["correction"]


@pytest.fixture(scope="module")
def anticipated(humanoid_walk, bvh_walk):
    """At 100 Hz, each input corrected with a 2 cm zone and a 0.2 s lookahead, and by hard switching."""
    h1, walk = humanoid_walk
    h2, mocap = bvh_walk
    return {
        "humanoid": (h1, coach_trainee(walk, h1, [floor(HUMANOID_FLOOR, HUMANOID_ZONE)], HUMANOID_FEET,
                                       lookahead=LOOKAHEAD),
                     coach_trainee(walk, h1, [floor(HUMANOID_FLOOR)], HUMANOID_FEET), 0.001),
        "bvh": (h2, coach_trainee(mocap, h2, [floor(9.0, BVH_ZONE)], BVH_FEET, rate=100.0, lookahead=LOOKAHEAD),
                coach_trainee(mocap, h2, [floor(9.0)], BVH_FEET, rate=100.0), 0.1),
    }


@pytest.mark.parametrize("name", ["humanoid", "bvh"])
def test_anticipating_makes_the_velocity_jump_10x_smaller_at_100_hz(anticipated, name):
    """The correction's joint velocities (trainee - coach) change 10x less than hard switching's where
    constraints come or go, at 100 Hz with a 2 cm zone; the trainee's own change there is the coach's
    (which at 100 Hz is already near half of hard switching's jump, so the trainee's cannot be 10x
    below it); no effector goes below the floor."""
    h, eased, hard, millimetre = anticipated[name]
    smooth, abrupt = boundary_jumps(eased), boundary_jumps(hard)
    assert abrupt["correction"] >= 10 * smooth["correction"]
    assert smooth["trainee"] <= 1.05 * smooth["coach"]
    assert eased.trainee_distance.min() > -0.1 * millimetre
    assert eased.summary()["after"]["violating_frames"] == 0
    assert eased.coach_distance.min() < -5 * millimetre


def test_anticipating_leaves_the_trainee_on_the_coach_outside_the_eased_spans(anticipated, humanoid_walk):
    """Wherever no effector of a chain is lifted, that chain's joints are the coach's exactly: on the
    file, and on the humanoid walk above a floor 5 cm lower (above the 1 cm one its toes are always
    near the floor or under it, so every frame of the walk is in an eased span)."""
    h1, walk = humanoid_walk
    lower = coach_trainee(walk, h1, [floor(-0.05, HUMANOID_ZONE)], HUMANOID_FEET, lookahead=LOOKAHEAD)
    for result, zone in ((anticipated["bvh"][1], BVH_ZONE), (lower, HUMANOID_ZONE)):
        for root, members in result.chains.items():
            feet = [result.effectors.index(m) for m in members]
            columns = result.columns[root]
            free = (result.lift[:, feet] == 0).all(axis=1)
            assert free.sum() >= 20, root
            assert np.array_equal(result.trainee[free][:, columns], result.coach[free][:, columns])
            assert np.abs(result.trainee[~free][:, columns] - result.coach[~free][:, columns]).max() > 0.01
            early = (result.lift[:, feet] > 0) & (result.coach_distance[:, feet] > zone)
            assert early.any(), root  # eased before the effector reaches the zone


def test_a_correction_that_starts_inside_a_zone_starts_smoothly(bvh_walk):
    """walk01's toes are in the zone at its first frame: the trainee starts on the step's fixed
    point, so its first frames change velocity no more than its later ones."""
    h, mocap = bvh_walk
    result = coach_trainee(mocap, h, [floor(9.0, 3.0)], BVH_FEET, rate=400.0)
    assert result.transition[0].any()
    correction = velocity_jumps(result.times, result.trainee - result.coach)
    assert correction[1:4].max() < 2 * correction[4:].max()


def test_the_corrected_walk_compresses_to_few_keys(cases):
    h, result, millimetre, level = cases["humanoid"]
    keys = compress(result.sequence, resolve_tolerance(h, result.sequence.names, "0.1%", "position"),
                    metric="position", hierarchy=h)
    assert keys.key_count() < 0.25 * result.sequence.key_count()
    values = keys.sample(result.times, h.dofs)
    feet = positions(h, values, result.effectors)
    assert (feet[..., 1] - level).min() > -3 * millimetre  # within the 0.1 % (1.75 mm) position bound


@pytest.mark.parametrize("name", ["humanoid", "bvh"])
def test_pictures_are_written(cases, tmp_path, name):
    h, result, _, _ = cases[name]
    written = plot_correction(result, h, tmp_path / "pictures", result.sequence)
    assert len(written) == 3
    for path in written:
        with open(path, "rb") as handle:
            assert handle.read(8) == b"\x89PNG\r\n\x1a\n"
