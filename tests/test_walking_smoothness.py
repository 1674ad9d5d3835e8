"""The walking generator's joint curves are C1: checked on the output at several sampling rates.

A velocity discontinuity (a kink) shows as a frame-to-frame change of the sampled velocity
that stays the same however finely the curve is sampled; on a C1 curve with bounded
acceleration it shrinks in proportion to the sampling interval. So the largest velocity
jump must roughly halve each time the rate doubles.
"""

import numpy as np
import pytest

from trackcore_generators import walking_model as model
from trackcore_generators.walking import Walking
from trackcore_generators.walking_measure import largest_velocity_jump
from trackcore.sequence import record

RATES = (100.0, 200.0, 400.0)
SPEEDS = (0.5, 1.0, 2.0, 3.0)
HALVING = 0.65  # how much of the jump may remain when the rate doubles (0.5 for a smooth curve)
PLANTED_NOT_YET = {"halving": (1.0, 3.0), "frame": (0.5, 2.0, 3.0)}  # the RVs where the planted walk misses a bar (docs/generators.md)


def _walk(figure, rv, feet, rate):
    duration = 1.2 * model.timing(rv).cycle  # every phase event of both legs at least once
    times, values = record(Walking(figure, rv=rv, feet=feet), duration, rate).frames()
    return times, values


def largest_frame_change(values):
    """The largest change of any joint between two frames."""
    return float(np.abs(np.diff(values, axis=0)).max())


def _cases(bar):
    """(rv, feet) for every speed and both modes; the planted walk's misses are strict expected failures."""
    missed = pytest.mark.xfail(strict=True, reason="the planted walk misses this bar here (docs/generators.md)")
    return [pytest.param(rv, feet, id=f"{rv:g}-{feet}",
                         marks=missed if feet == "planted" and rv in PLANTED_NOT_YET[bar] else ())
            for rv in SPEEDS for feet in ("model", "planted")]


@pytest.mark.parametrize("rv, feet", _cases("halving"))
def test_velocity_jumps_shrink_with_finer_sampling(humanoid, rv, feet):
    jumps = [largest_velocity_jump(*_walk(humanoid, rv, feet, rate)) for rate in RATES]
    for coarse, fine in zip(jumps, jumps[1:]):
        assert fine <= HALVING * coarse, jumps


@pytest.mark.parametrize("rv, feet", _cases("frame"))
def test_no_joint_moves_much_faster_than_the_models_own_curves(humanoid, rv, feet):
    """Planting may bend the legs off the model, not make them snap: per frame at 100 Hz no joint
    changes by more than 1.5 times the largest change of the model's own curves."""
    model_step = largest_frame_change(_walk(humanoid, rv, "model", RATES[0])[1])
    assert largest_frame_change(_walk(humanoid, rv, feet, RATES[0])[1]) <= 1.5 * model_step
