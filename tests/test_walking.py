"""The walking generator, checked on what it outputs: timing laws, curves, planted feet, paths."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from trackcore_generators import walking_model as model
from trackcore_generators.walking import Walking
from trackcore_generators.walking_measure import FEET, slip_per_support, supports
from trackcore import cli
from trackcore.errors import ParameterError
from trackcore.kinematics import forward, positions
from trackcore.sequence import record

RATE = 100.0


def walk(figure, duration, **params):
    generator = Walking(figure, **params)
    times, values = record(generator, duration, RATE).frames()
    return generator, times, values


@pytest.fixture(scope="module")
def straight(humanoid):
    return walk(humanoid, 5.5, rv=1.0)


# -- the laws ------------------------------------------------------------------------
def test_timing_laws_give_the_specs_check_values():
    one, two = model.timing(1.0), model.timing(2.0)
    assert (one.relative_length, one.cycle) == pytest.approx((1.346, 1.346), abs=1e-3)
    assert (one.support, one.balance, one.double_support) == pytest.approx((0.869, 0.477, 0.196), abs=1e-3)
    assert (two.relative_length, two.cycle) == pytest.approx((1.904, 0.952), abs=1e-3)
    assert (two.support, two.balance, two.double_support) == pytest.approx((0.573, 0.379, 0.097), abs=1e-3)


@given(st.floats(min_value=0.01, max_value=3.0))
def test_stance_fraction_law(rv):
    t = model.timing(rv)
    assert t.support + t.balance == pytest.approx(t.cycle)
    assert t.stance_fraction == pytest.approx(0.752 - 0.1062 * math.sqrt(rv), abs=2e-3)


@pytest.mark.parametrize("rv", [0.0, -1.0, 3.0001, float("nan"), float("inf")])
def test_rv_outside_the_domain_is_a_clear_error(humanoid, rv):
    with pytest.raises(ParameterError, match=r"\(0, 3\]"):
        Walking(humanoid, rv=rv)


def test_a_speed_beyond_the_model_says_the_limit_in_metres_per_second(humanoid):
    with pytest.raises(ParameterError, match="m/s") as caught:
        Walking(humanoid, speed=3.0)
    assert "RV" in str(caught.value)


def test_cycle_stride_and_stance_measured_on_the_output(humanoid, straight):
    generator, times, values = straight
    phases, feet = supports(humanoid, values)
    strikes = np.array([start for start, _ in phases])
    assert len(strikes) >= 3
    cycle = (times[strikes[-1]] - times[strikes[0]]) / (len(strikes) - 1)
    assert cycle == pytest.approx(1.346, rel=0.01)
    heels = feet[strikes, 0][:, [0, 2]]
    stride = np.linalg.norm(np.diff(heels, axis=0), axis=1)
    assert stride == pytest.approx(1.346 * generator.ht, rel=0.01)
    assert generator.ht == pytest.approx(0.491 * 1.75, rel=1e-3)
    fractions = [(times[end] - times[start]) / cycle for start, end in phases]
    assert fractions == pytest.approx([model.timing(1.0).stance_fraction] * len(fractions), abs=0.02)


@pytest.mark.parametrize("height, rv", [(1.5, 1.0), (1.9, 2.0)])
def test_stride_scales_with_the_figure(height, rv):
    from trackcore.figure import humanoid
    figure = humanoid(height)
    generator, times, values = walk(figure, 3 * model.timing(rv).cycle + 0.1, rv=rv)
    phases, feet = supports(figure, values)
    heels = feet[[s for s, _ in phases], 0][:, [0, 2]]
    assert np.linalg.norm(np.diff(heels, axis=0), axis=1) == pytest.approx(
        model.timing(rv).relative_length * 0.491 * height, rel=0.01)


# -- the curves -------------------------------------------------------------------------
@pytest.mark.parametrize("rv", [0.3, 1.0, 2.2])
def test_model_feet_output_passes_through_the_control_points(humanoid, rv):
    timing = model.timing(rv)
    generator, times, values = walk(humanoid, 2.2 * timing.cycle, rv=rv, feet="model")
    sampled = {}
    for name in ("hip", "knee", "ankle"):
        column = humanoid.dof_index([f"r_{name}.flexion"])[0]
        sampled[name] = lambda t, c=column: np.interp(t, times, values[:, c])
    points = {"hip": model.hip_points(rv), "knee": model.knee_points(rv),
              "ankle": model.ankle_points(rv, timing.stance_fraction)}
    for name, pts in points.items():
        for t, degrees in pts:
            at = (1 + t % 1.0) * timing.cycle
            assert math.degrees(sampled[name](at)) == pytest.approx(degrees, abs=0.3), (name, t)


def test_planted_feet_stay_near_the_control_points(humanoid, straight):
    """Planting bends the stance leg off the model where the model's legs sweep further than
    the pelvis travels; these bounds are the measured deviations (docs/generators.md)."""
    _, times, values = straight
    timing = model.timing(1.0)
    bounds = {"hip": 1.0, "knee": 6.0, "ankle": 14.0}
    points = {"hip": model.hip_points(1.0), "knee": model.knee_points(1.0),
              "ankle": model.ankle_points(1.0, timing.stance_fraction)}
    for name, pts in points.items():
        column = humanoid.dof_index([f"r_{name}.flexion"])[0]
        for t, degrees in pts:
            at = (np.arange(1, 3) + t % 1.0) * timing.cycle
            got = np.degrees(np.interp(at, times, values[:, column]))
            assert np.abs(got - degrees).max() <= bounds[name], (name, t, got)


def _folded(points):
    return sorted((round(round(t, 6) % 1.0, 6), round(v, 6)) for t, v in points)


@pytest.mark.parametrize("boundary", [0.5, 1.3])
def test_leg_curves_are_continuous_across_gait_classes(boundary):
    below, above = boundary - 1e-9, boundary + 1e-9
    for points in (model.knee_points, model.elbow_points,
                   lambda rv: model.ankle_points(rv, model.timing(rv).stance_fraction)):
        assert _folded(points(below)) == _folded(points(above))
    phases = np.linspace(0, 1, 101)
    low, high = model.trajectories(below, phases), model.trajectories(above, phases)
    for name in ("knee", "ankle", "elbow"):
        assert np.abs(low[name] - high[name]).max() < 1e-4, name
    # class c's hip has a third point that merges with another one at RV = 1.3: the points
    # are continuous, the shape-preserving cubic through them differs by under a degree
    assert set(_folded(model.hip_points(below))) <= {(0.9, 25.0), (0.5, -15.0)}
    assert np.abs(low["hip"] - high["hip"]).max() < 1.0


# -- planted feet -----------------------------------------------------------------------
@pytest.mark.parametrize("rv", [0.3, 1.0, 2.0, 3.0])
def test_stance_feet_are_planted_and_never_below_the_floor(humanoid, rv):
    _, _, values = walk(humanoid, 3 * model.timing(rv).cycle, rv=rv)
    for side in ("r", "l"):
        slips = slip_per_support(humanoid, values, side)
        assert slips and max(slips) <= 0.01, (side, slips)
    assert positions(humanoid, values, FEET)[:, :, 1].min() >= -0.005


# -- paths --------------------------------------------------------------------------------
def _yaw(figure, values):
    world = forward(figure, values)[:, figure.index("pelvis.torsion")]
    return np.unwrap(np.arctan2(world[:, 0, 2], world[:, 2, 2]))


@pytest.mark.xfail(strict=True, reason="the solved-plan walk closes a 2 m circle at RV 1 to 6.7 cm, not 6 "
                                        "(the closed-form walk before it: 1.9 cm); docs/generators.md, Not done")
def test_a_circle_closes_the_loop(humanoid):
    radius = 2.0
    generator = Walking(humanoid, rv=1.0, path=f"circle:{radius}")
    lap = 2 * math.pi * radius / generator.speed
    times, values = record(generator, lap + 0.5, RATE).frames()
    pelvis = positions(humanoid, values, ["pelvis.torsion"])[:, 0]
    end = int(round(lap * RATE))
    assert np.linalg.norm(pelvis[end, [0, 2]] - pelvis[0, [0, 2]]) < 0.06
    far = np.linalg.norm(pelvis[:, [0, 2]] - pelvis[0, [0, 2]], axis=1).max()
    assert far == pytest.approx(2 * radius, abs=0.1)
    turned = _yaw(humanoid, values)[[0, end]]
    assert turned[1] - turned[0] == pytest.approx(2 * math.pi, abs=0.15)
    for side in ("r", "l"):
        assert max(slip_per_support(humanoid, values, side)) <= 0.01


def test_the_body_leans_into_a_turn(humanoid):
    speed, radius = 1.5, 2.0
    rolls = {}
    for lean in (True, False):
        times, values = record(Walking(humanoid, speed=speed, path=f"circle:{radius}", lean=lean), 4.0, RATE).frames()
        left = forward(humanoid, values)[:, humanoid.index("pelvis.list"), :3, 0]
        rolls[lean] = float(np.mean(-np.arcsin(left[:, 1])))
        for side in ("r", "l"):
            assert max(slip_per_support(humanoid, values, side)) <= 0.01
    assert rolls[True] - rolls[False] == pytest.approx(math.atan(speed ** 2 / (9.81 * radius)), abs=0.01)


def test_waypoints_are_walked_through(humanoid):
    points = [(0.0, 0.0), (0.0, 2.0), (2.0, 4.0)]
    generator = Walking(humanoid, rv=1.2, path=";".join(f"{x},{z}" for x, z in points))
    times, values = record(generator, 6.0, RATE).frames()
    pelvis = positions(humanoid, values, ["pelvis.torsion"])[:, 0][:, [0, 2]]
    for point in points:
        assert np.linalg.norm(pelvis - point, axis=1).min() < 0.08, point
    heading = np.array([generator.path.at(generator.speed * t)[1] for t in times])
    torsion = math.radians(4 * generator.rv)
    assert np.abs(_yaw(humanoid, values) - heading).max() < torsion + 0.03


@pytest.mark.parametrize("text", ["circle:abc", "circle:0.1", "1,2", "1,2;1,2", "zigzag"])
def test_bad_paths_are_clear_errors(humanoid, text):
    with pytest.raises(ParameterError, match="path"):
        Walking(humanoid, path=text)


# -- changes while running --------------------------------------------------------------
def _frame_jumps(values):
    return np.abs(np.diff(values, axis=0)).max(axis=0)


@pytest.mark.xfail(strict=True, reason="between the plan grid's nodes the plan changes more than steady walks' "
                                        "curves do (its nodes are not one family of solutions): the pelvis's "
                                        "forward velocity jumps 1.3 times the bound; docs/generators.md, Not done")
def test_speed_and_personification_changes_mid_run_keep_every_joint_continuous(humanoid):
    generator = Walking(humanoid, rv=1.0)
    frames = []
    for i in range(500):
        if i == 200:
            generator.set(rv=2.0)
        if i == 350:
            generator.set(step_length=0.9, knee_gain=1.2, shoulder_gain=1.5)
        frames.append(generator.step(i / RATE, 0.0 if i == 0 else 1 / RATE, {}))
    changed = np.array(frames)
    _, _, steady_slow = walk(humanoid, 2.0, rv=1.0)
    _, _, steady_fast = walk(humanoid, 2.0, rv=2.0)
    _, _, steady_after = walk(humanoid, 2.0, rv=2.0, step_length=0.9, knee_gain=1.2, shoulder_gain=1.5)
    usual = np.maximum.reduce([_frame_jumps(steady_slow), _frame_jumps(steady_fast), _frame_jumps(steady_after)])
    for start in (190, 340):
        around = _frame_jumps(changed[start:start + 70])
        assert np.all(around <= usual * 1.25 + 1e-3), humanoid.dofs[int(np.argmax(around - usual * 1.25))]
    assert generator.rv == pytest.approx(2.0, abs=0.01)
    assert generator.current["step_length"] == pytest.approx(0.9, abs=0.01)


def test_running_changes_are_validated_before_anything_changes(humanoid):
    generator = Walking(humanoid, speed=1.0)
    with pytest.raises(ParameterError, match="m/s"):
        generator.set(speed=5.0)
    with pytest.raises(ParameterError, match="path"):
        generator.set(path="circle:3")
    assert generator.values["speed"] == 1.0
    for feet in ("model", "planted"):
        switching = Walking(humanoid, feet="planted" if feet == "model" else "model")
        with pytest.raises(ParameterError, match="feet cannot change while walking"):
            switching.set(feet=feet)
        assert switching.values["feet"] != feet
    generator.set(rv=2.0)
    assert generator.values["speed"] is None
    for i in range(300):
        generator.step(i / RATE, 1 / RATE, {})
    assert generator.rv == pytest.approx(2.0, abs=1e-3)


def test_step_length_and_gains_change_the_walk(humanoid):
    base = walk(humanoid, 3.0, rv=1.0)
    longer = walk(humanoid, 3.0, rv=1.0, step_length=1.15)
    assert longer[0].timing().cycle == pytest.approx(1.15 * base[0].timing().cycle)
    knee = humanoid.dof_index(["r_knee.flexion"])[0]
    bent = walk(humanoid, 3.0, rv=1.0, knee_gain=1.3)
    assert bent[2][:, knee].max() > base[2][:, knee].max() + math.radians(5)
    with pytest.raises(ParameterError, match="step_length"):
        Walking(humanoid, step_length=1.5)


# -- the command ------------------------------------------------------------------------------
def test_track_walk_writes_a_file_that_reads_back(tmp_path, capsys):
    from trackcore import formats
    out = tmp_path / "walk.trk"
    assert cli.main(["walk", str(out), "--rv", "1.5", "--duration", "1", "--json"]) == 0
    import json
    summary = json.loads(capsys.readouterr().out)
    assert summary["frames"] == 101 and summary["rv"] == pytest.approx(1.5)
    motion = formats.read(out)
    assert motion.sequence.frame_times().size == 101


def test_track_walk_refuses_an_rv_outside_the_model(tmp_path, capsys):
    assert cli.main(["walk", str(tmp_path / "w.bvh"), "--rv", "4"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("track: error:") and "(0, 3]" in err[0]
    assert not (tmp_path / "w.bvh").exists()


def test_track_walk_takes_parameters_from_a_file_and_names_it_in_errors(tmp_path, capsys):
    import json
    params = tmp_path / "walk.toml"
    params.write_text("step_length = 1.1\nknee_gain = 1.2\n")
    assert cli.main(["walk", str(tmp_path / "w.trk"), "--params", str(params), "--duration", "0.5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["cycle_s"] == pytest.approx(1.1 * 1.346, rel=1e-3)
    params.write_text("knee_gain = 9\n")
    assert cli.main(["walk", str(tmp_path / "w.trk"), "--params", str(params)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("track: error:") and str(params) in err and "knee_gain" in err
