"""What lets a long take stay within memory gives what the whole-array paths give: positions computed in
chunks of frames, the player sampling its frames a chunk at a time, and sampling at key instants (values
or slopes taken from the keys, no curve built)."""

import numpy as np
from hypothesis import given, settings, strategies as st

from trackcore import kinematics
from trackcore.formats import bvh
from trackcore.kinematics import MotionRoot
from trackcore.nodes import player
from trackcore.sequence import Sequence
from trackcore.track import SlopeMode, Track


def test_positions_in_chunks_equal_one_propagation(bvh_dir, monkeypatch):
    motion = bvh.read(bvh_dir / "walk01_zxy.bvh")
    h, values = motion.hierarchy, motion.sequence.frames()[1]
    whole = kinematics.positions(h, values)
    held = kinematics.forward(h, values)[:, 5]  # a root held per frame is cut with its frames
    rooted = kinematics.positions(h, values, root=MotionRoot(5, held))
    monkeypatch.setattr(kinematics, "CHUNK_FRAMES", 7)  # 101 frames: 14 whole chunks and a short one
    assert np.array_equal(kinematics.positions(h, values), whole)
    assert np.array_equal(kinematics.positions(h, values, root=MotionRoot(5, held)), rooted)
    assert np.allclose(rooted, whole, atol=1e-9 * np.ptp(whole))


class Recorder:
    def __init__(self):
        self.frames = []

    def send(self, topic, fields, retain=False):
        if topic.startswith("frame/"):
            self.frames.append(fields)

    def beat(self, state, **fields):
        pass


def test_the_player_sends_the_frames_it_samples_a_chunk_at_a_time(bvh_dir, monkeypatch):
    motion = bvh.read(bvh_dir / "walk01_zxy.bvh")
    times, values, velocities, keyed = player.frames(motion)
    monkeypatch.setattr(player, "CHUNK_FRAMES", 16)
    sent = Recorder()
    assert player.play(motion, sent, "walk", speed=1e9, loop=True, stopped=lambda: len(sent.frames) >= 130) == 130
    laps = np.arange(130) % times.size
    for field, expected in (("values", values), ("velocities", velocities), ("keyed", keyed)):
        got = np.array([np.frombuffer(f[field], dtype=expected.dtype) if isinstance(f[field], bytes)
                        else np.asarray(f[field]) for f in sent.frames])
        assert np.array_equal(got, expected[laps]), field


@st.composite
def keyed_everywhere(draw):
    frames, width = draw(st.integers(2, 25)), draw(st.integers(1, 4))
    times = np.cumsum(draw(st.lists(st.floats(0.01, 1.0), min_size=frames, max_size=frames)))
    values = np.array(draw(st.lists(st.floats(-1e3, 1e3), min_size=frames * width,
                                    max_size=frames * width))).reshape(frames, width)
    modes = draw(st.sampled_from([None, SlopeMode.CARDINAL, SlopeMode.CLAMPED, SlopeMode.LINEAR,
                                  SlopeMode.STEPPED, SlopeMode.FLAT]))
    picks = draw(st.lists(st.integers(0, frames - 1), min_size=1, max_size=2 * frames))
    return times, values, modes, times[picks]


@settings(max_examples=120, deadline=None)
@given(keyed_everywhere())
def test_sampling_at_key_instants_equals_the_curves(case):
    times, values, mode, at = case
    names = [f"t{j}" for j in range(values.shape[1])]
    if mode is None:  # a sequence made of frames (cardinal slopes resolved for every track at once)
        sequence = Sequence.from_frames(times, names, values)
        tracks = [Track(times, values[:, j], modes=SlopeMode.CARDINAL) for j in range(len(names))]
    else:
        tracks = [Track(times, values[:, j], modes=mode) for j in range(len(names))]
        sequence = Sequence.from_tracks(dict(zip(names, tracks)))
    sampled, slopes = sequence.sample(at), sequence.sample(at, derivative=True)
    scale = 1.0 + np.abs(values).max() / np.diff(times).min()
    for j, track in enumerate(tracks):
        assert np.array_equal(sampled[:, j], values[np.searchsorted(times, at), j])
        assert np.allclose(sampled[:, j], track(at), rtol=1e-12, atol=1e-9)
        assert np.allclose(slopes[:, j], track.derivative(at), rtol=1e-9, atol=1e-9 * scale)
