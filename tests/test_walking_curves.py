"""Measured trajectory sets replacing the walking model's curves."""

import math

import numpy as np
import pytest

from trackcore_generators.walking import Walking
from trackcore.errors import ParameterError
from trackcore.sequence import record

MEASURED = """
[knee]
points = [[0.0, 5], [0.12, 18], [0.4, 6], [0.72, 62], [0.98, 4]]

[[ankle.by_rv]]
rv = 0.8
points = [[0.0, 0], [0.08, -6], [0.45, 10], [0.62, -18], [0.85, 0]]
[[ankle.by_rv]]
rv = 1.6
points = [[0.0, 2], [0.08, -8], [0.45, 12], [0.62, -24], [0.85, 2]]
"""


def _curve(figure, times, values, dof, phase, cycle):
    column = figure.dof_index([dof])[0]
    return math.degrees(np.interp((1 + phase) * cycle, times, values[:, column]))


def test_a_measured_set_replaces_the_models_curves(humanoid, tmp_path):
    path = tmp_path / "measured.toml"
    path.write_text(MEASURED)
    generator = Walking(humanoid, rv=1.2, curves=str(path), feet="model")
    cycle = generator.timing().cycle
    times, values = record(generator, 2.2 * cycle, 100).frames()
    assert _curve(humanoid, times, values, "r_knee.flexion", 0.12, cycle) == pytest.approx(18, abs=0.3)
    assert _curve(humanoid, times, values, "r_ankle.flexion", 0.08, cycle) == pytest.approx(-7, abs=0.3)
    assert _curve(humanoid, times, values, "r_hip.flexion", 0.5, cycle) == pytest.approx(-15, abs=0.3)


def test_a_measured_set_still_walks_with_planted_feet(humanoid, tmp_path):
    path = tmp_path / "measured.toml"
    path.write_text(MEASURED)
    values = record(Walking(humanoid, rv=1.2, curves=str(path)), 3.0, 100).frames()[1]
    assert np.all(np.isfinite(values))


@pytest.mark.parametrize("text, words", [
    ("[spine]\npoints = [[0, 1], [0.5, 2]]\n", ["unknown curve", "spine"]),
    ("[knee]\npoints = [[0, 1]]\n", ["knee", "two points"]),
    ("[knee]\nvalues = 3\n", ["knee", "points"]),
    ("[[knee.by_rv]]\nrv = 1\npoints = [[0, 1], [0.5, 2]]\n[[knee.by_rv]]\nrv = 2\npoints = [[0, 1], [0.3, 2], [0.6, 1]]\n",
     ["as many points"]),
])
def test_bad_sets_are_clear_errors(humanoid, tmp_path, text, words):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ParameterError) as caught:
        Walking(humanoid, curves=str(path))
    for word in words:
        assert word in str(caught.value)
