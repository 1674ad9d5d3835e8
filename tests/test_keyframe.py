"""The keyframe generator: key poses from Python or a file, interpolated by Hermite tracks."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackcore_generators.keyframe import Keyframe
from trackcore.errors import ParameterError
from trackcore.generator import create
from trackcore.sequence import record

KEYS = {"r_shoulder.flexion": [(0.0, 0.0), (1.0, 80.0), (2.0, 20.0)], "pelvis.ty": [(0.0, 0.0), (2.0, -0.1)]}


def test_values_hit_every_key_in_radians_and_lengths(humanoid):
    generator = Keyframe.from_keys(humanoid, KEYS)
    shoulder, ty = humanoid.dof_index(["r_shoulder.flexion", "pelvis.ty"])
    for t, degrees in KEYS["r_shoulder.flexion"]:
        values, _ = generator.step(t, 0.0, {})
        assert values[shoulder] == pytest.approx(math.radians(degrees))
    assert generator.step(2.0, 0.0, {})[0][ty] == pytest.approx(-0.1)
    others = np.delete(generator.step(0.7, 0.0, {})[0], [shoulder, ty])
    assert np.all(others == 0.0)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-90, 90), min_size=3, max_size=8))
def test_clamped_keys_never_overshoot_their_neighbours(values):
    from trackcore.figure import humanoid
    figure = humanoid()
    keys = {"r_elbow.flexion": [(float(i), v) for i, v in enumerate(values)]}
    generator = Keyframe.from_keys(figure, keys, slope="clamped")
    column = figure.dof_index(["r_elbow.flexion"])[0]
    for i in range(len(values) - 1):
        low, high = sorted(values[i:i + 2])
        between = [math.degrees(generator.step(i + u, 0.0, {})[0][column]) for u in np.linspace(0, 1, 11)]
        assert min(between) >= low - 1e-6 and max(between) <= high + 1e-6


def test_velocities_are_the_derivative_of_the_values(humanoid):
    generator = Keyframe.from_keys(humanoid, KEYS, slope="cardinal")
    column = humanoid.dof_index(["r_shoulder.flexion"])[0]
    for t in (0.3, 0.9, 1.4):
        _, velocity = generator.step(t, 0.0, {})
        ahead, behind = generator.step(t + 1e-5, 0, {})[0], generator.step(t - 1e-5, 0, {})[0]
        assert velocity[column] == pytest.approx((ahead[column] - behind[column]) / 2e-5, rel=1e-4)


def test_loop_repeats_the_keyed_span(humanoid):
    generator = Keyframe.from_keys(humanoid, KEYS, loop=True)
    assert generator.step(2.5, 0, {})[0] == pytest.approx(generator.step(0.5, 0, {})[0])
    held = Keyframe.from_keys(humanoid, KEYS)
    assert held.step(2.5, 0, {})[0] == pytest.approx(held.step(2.0, 0, {})[0])


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_keys_from_a_file_through_the_plugin_manager(humanoid, tmp_path, suffix):
    path = tmp_path / f"keys{suffix}"
    if suffix == ".json":
        path.write_text(json.dumps({"keys": {k: [list(p) for p in v] for k, v in KEYS.items()}}))
    else:
        path.write_text("[keys]\n" + "".join(f'"{k}" = {[list(p) for p in v]}\n' for k, v in KEYS.items()))
    generator = create("keyframe", humanoid, {"keys": str(path)})
    sequence = record(generator, 2.0, 50)
    assert np.degrees(sequence.sample([1.0], ["r_shoulder.flexion"])[0, 0]) == pytest.approx(80.0)


@pytest.mark.parametrize("text, words", [
    ('[keys]\n"no_such.dof" = [[0, 1]]\n', ["no DOF", "no_such.dof"]),
    ('[keys]\n"r_elbow.flexion" = [[1, 0], [0, 5]]\n', ["r_elbow.flexion", "increase"]),
    ('[keys]\n"r_elbow.flexion" = [[1, 0, 3]]\n', ["pair"]),
    ('title = "no keys here"\n', ["keys"]),
    ('[keys\n', ["keys.toml"]),
])
def test_bad_key_files_are_clear_errors(humanoid, tmp_path, text, words):
    path = tmp_path / "keys.toml"
    path.write_text(text)
    with pytest.raises(ParameterError) as caught:
        create("keyframe", humanoid, {"keys": str(path)})
    for word in words:
        assert word in str(caught.value)


def test_no_keys_at_all_is_an_error(humanoid):
    with pytest.raises(ParameterError, match="no keys"):
        Keyframe(humanoid)
