"""A Sequence made of frames resolves its cardinal slopes only when asked, and then they, its tracks and
its samples between frames are those of tracks built eagerly from the same keys; the frame rows it keeps
are shared, never copied twice, and nobody can change them."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from trackcore.formats import bvh
from trackcore.sequence import Sequence, _Deferred
from trackcore.track import SlopeMode, Track


@st.composite
def frame_arrays(draw):
    frames, width = draw(st.integers(1, 30)), draw(st.integers(1, 5))
    steps = draw(st.lists(st.floats(0.01, 1.0), min_size=frames, max_size=frames))
    values = draw(st.lists(st.floats(-1e3, 1e3), min_size=frames * width, max_size=frames * width))
    return np.cumsum(steps), np.array(values).reshape(frames, width)


@settings(max_examples=80, deadline=None)
@given(frame_arrays())
def test_lazy_cardinal_slopes_equal_eager_tracks(case):
    times, values = case
    names = [f"t{j}" for j in range(values.shape[1])]
    sequence = Sequence.from_frames(times, names, values)
    assert all(isinstance(sequence.channels[n]._slopes, _Deferred) for n in names)
    between = np.concatenate([times, (times[:-1] + times[1:]) / 2, [times[0] - 1, times[-1] + 1]])
    sampled = sequence.sample(between)
    for j, name in enumerate(names):
        eager = Track(times, values[:, j], modes=SlopeMode.CARDINAL)
        channel = sequence.channels[name]
        assert np.array_equal(channel.slopes, eager.slopes)
        assert np.array_equal(channel.modes, eager.modes)
        assert np.array_equal(sequence.track(name)(between), eager(between))
        assert np.allclose(sampled[:, j], eager(between), rtol=1e-12, atol=1e-9)


def test_velocities_are_kept_as_free_slopes():
    times, values = np.arange(4.0), np.arange(8.0).reshape(4, 2)
    sequence = Sequence.from_frames(times, ["a", "b"], values, velocities=-values)
    assert np.array_equal(sequence.channels["b"].slopes, -values[:, 1])
    assert np.all(sequence.channels["a"].modes == SlopeMode.FREE)


def test_a_read_file_keeps_its_rows_once_and_read_only(bvh_dir):
    motion = bvh.read(bvh_dir / "cmu_01_01.bvh")
    channels = list(motion.sequence.channels.values())
    rows = channels[0].values.base
    assert rows.shape == (len(channels), motion.sequence.times.size)
    assert all(ch.values.base is rows for ch in channels) and not rows.flags.writeable
    with pytest.raises(ValueError):
        channels[3].values[0] = 1.0
    frames = motion.sequence.frames()[1]
    frames[0, 0] = 99.0  # what the caller gets is its own
    assert channels[0].values[0] != 99.0


def test_a_callers_array_is_copied_so_later_changes_change_nothing():
    values = np.zeros((3, 2))
    sequence = Sequence.from_frames(np.arange(3.0), ["a", "b"], values)
    values[:] = 5.0
    assert np.all(sequence.channels["a"].values == 0.0) and np.all(sequence.channels["b"].slopes == 0.0)
