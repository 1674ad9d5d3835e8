"""Issue 15's bars for the default planted walk, on the built-in humanoid, per RV.

Planted: no stance slip over 1 mm in any support phase of 5 cycles and no heel or toe tip below
the floor (to 0.01 mm), straight and on a 2 m circle, RV 0.3 to 3. The model's: the sagittal hip, knee
and ankle angles, measured from joint positions, within 1 / 2 / 3 degrees RMS of the
``feet = "model"`` walk's and within 6 degrees at every frame, RV 0.5 to 2. (C1 is
tests/test_walking_smoothness.py.) A bar the walk does not meet yet is a strict expected
failure, with its measured figure in docs/generators.md, so meeting it shows as an unexpected pass.
"""

import functools

import pytest

from trackcore_generators import walking_measure as measure
from trackcore_generators import walking_model as model
from trackcore_generators.walking import Walking
from trackcore.figure import humanoid
from trackcore.sequence import record

RATE, CYCLES = 100.0, 5
SLIP, FLOOR = 1e-3, -1e-5
RMS, LARGEST = {"hip": 1.0, "knee": 2.0, "ankle": 3.0}, 6.0
NOT_YET = "issue 15: the planted walk misses this bar (docs/generators.md, the table per RV)"
HOLD_MISSED = ()  # the RVs where the planted walk misses the stance and floor bar,
ANGLES_MISSED = (0.5, 1.0, 2.0)  # and where it misses the bar of the model's angles


@functools.lru_cache(maxsize=None)
def _walk(rv, path="straight", feet="planted"):
    duration = CYCLES * model.timing(rv).cycle
    return record(Walking(humanoid(), rv=rv, path=path, feet=feet), duration, RATE).frames()[1]


def _speeds(speeds, failing):
    return [pytest.param(rv, marks=pytest.mark.xfail(strict=True, reason=NOT_YET)) if rv in failing else rv
            for rv in speeds]


@pytest.mark.parametrize("path", ["straight", "circle:2"])
@pytest.mark.parametrize("rv", _speeds((0.3, 0.5, 1.0, 1.5, 2.0, 3.0), failing=HOLD_MISSED))
def test_stance_feet_hold_within_a_millimetre_and_stay_above_the_floor(rv, path):
    figure, values = humanoid(), _walk(rv, path)
    for side in ("r", "l"):
        slips = measure.slip_per_support(figure, values, side)
        assert slips and max(slips) <= SLIP, (side, slips)
    assert measure.lowest_foot(figure, values) >= FLOOR


@pytest.mark.parametrize("rv", _speeds((0.5, 1.0, 1.5, 2.0), failing=ANGLES_MISSED))
def test_leg_angles_stay_near_the_models(rv):
    differences = measure.difference_from_model(humanoid(), _walk(rv), _walk(rv, feet="model"))
    for joint, (rms, largest) in differences.items():
        assert rms <= RMS[joint] and largest <= LARGEST, differences
