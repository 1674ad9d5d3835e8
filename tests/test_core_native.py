"""The native .trk format and CSV export; sequences on a common time base; record()."""

import msgpack
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackcore.errors import EditError, FormatError, ParameterError
from trackcore.formats import csv, native
from trackcore.hierarchy import Hierarchy, Node, NodeType
from trackcore.sequence import Motion, Sequence, record
from trackcore.track import SlopeMode, Track


@st.composite
def sequences(draw):
    base = np.cumsum(draw(st.lists(st.floats(0.001, 2.0), min_size=2, max_size=40)))
    tracks = {}
    for k in range(draw(st.integers(1, 6))):
        keyed = sorted(draw(st.sets(st.integers(0, base.size - 1), min_size=1, max_size=base.size)))
        n = len(keyed)
        values = draw(st.lists(st.floats(-1e3, 1e3), min_size=n, max_size=n))
        slopes = draw(st.lists(st.floats(-1e3, 1e3), min_size=n, max_size=n))
        modes = draw(st.lists(st.sampled_from(list(SlopeMode)), min_size=n, max_size=n))
        tracks[f"joint:{k}.Xrotation"] = Track(base[keyed], values, slopes, modes,
                                               tension=draw(st.floats(0, 0.9)))
    return Sequence.from_tracks(tracks, rate=draw(st.sampled_from([None, 24.0, 120.0])))


@given(sequences())
@settings(max_examples=60, deadline=None)
def test_trk_round_trip_is_exact(tmp_path_factory, sequence):
    from trackcore.figure import humanoid
    path = tmp_path_factory.mktemp("trk") / "motion.trk"
    figure = humanoid(1.6)
    native.write(path, Motion(figure, sequence, meta={"note": "x"}))
    again = native.read(path)
    assert again.hierarchy.to_dict() == figure.to_dict()
    assert again.meta["note"] == "x"
    seq = again.sequence
    assert np.array_equal(seq.times, sequence.times) and seq.rate == sequence.rate
    assert list(seq.channels) == list(sequence.channels)
    for name, ch in sequence.channels.items():
        got = seq.channels[name]
        for field in ("index", "values", "slopes", "modes"):
            assert np.array_equal(getattr(got, field), getattr(ch, field)), field
        assert got.tension == ch.tension
        probe = np.linspace(sequence.start, sequence.end, 50)
        assert np.array_equal(seq.track(name)(probe), sequence.track(name)(probe))


def trk_bytes(tmp_path):
    from trackcore.figure import humanoid
    path = tmp_path / "m.trk"
    sequence = Sequence.from_frames(np.arange(3) / 10, ["a"], np.ones((3, 1)), rate=10)
    native.write(path, Motion(humanoid(), sequence))
    return path.read_bytes()


def test_newer_versions_are_refused(tmp_path):
    payload = msgpack.unpackb(trk_bytes(tmp_path))
    payload["version"] = native.VERSION + 1
    path = tmp_path / "new.trk"
    path.write_bytes(msgpack.packb(payload))
    with pytest.raises(FormatError, match="newer trackcore"):
        native.read(path)


@pytest.mark.parametrize("cut", [1, 10, 100, 1000, -1])
def test_truncated_files_are_refused(tmp_path, cut):
    data = trk_bytes(tmp_path)
    path = tmp_path / "cut.trk"
    path.write_bytes(data[:cut])
    with pytest.raises(FormatError) as caught:
        native.read(path)
    assert caught.value.path == str(path)


@pytest.mark.parametrize("content, message", [
    (b"", "truncated"),
    (msgpack.packb({"format": "other"}), "no trackcore header"),
    (msgpack.packb([1, 2, 3]), "no trackcore header"),
    (b"HIERARCHY\nROOT x\n", "not a .trk"),
    (msgpack.packb({"format": "trackcore", "version": 1, "hierarchy": {}, "sequences": []}), "ill-formed"),
])
def test_foreign_and_broken_files_are_refused(tmp_path, content, message):
    path = tmp_path / "x.trk"
    path.write_bytes(content)
    with pytest.raises(FormatError, match=message):
        native.read(path)


def test_a_failed_write_leaves_the_previous_file_intact(tmp_path, monkeypatch):
    path = tmp_path / "m.trk"
    path.write_bytes(b"previous")

    def packing_fails(*args, **kwargs):  # the model holds plain data only, so fail the packing itself
        raise MemoryError("packing failed inside the write")

    monkeypatch.setattr(native.msgpack, "packb", packing_fails)
    sequence = Sequence.from_frames([0.0], ["a"], [[1.0]], rate=1)
    with pytest.raises(MemoryError):
        native.write(path, Motion(Hierarchy([Node("eye", NodeType.CAMERA)]), sequence))
    assert path.read_bytes() == b"previous"
    assert [p.name for p in tmp_path.iterdir()] == ["m.trk"]


def test_csv_export_samples_at_the_asked_rate(tmp_path):
    track = Track([0.0, 1.0], [0.0, 2.0], modes="linear")
    motion = Motion(None, Sequence.from_tracks({"a": track, "b,c": Track([0.0], [5.0])}, rate=4))
    path = tmp_path / "m.csv"
    csv.write(path, motion, rate=10)
    lines = path.read_text().splitlines()
    assert lines[0] == 'time,a,"b,c"'
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    assert table.shape == (11, 3)
    assert np.allclose(table[:, 1], np.linspace(0, 2, 11)) and np.all(table[:, 2] == 5)


def test_tracks_share_the_sequence_time_base():
    seq = Sequence.from_tracks({"a": Track([0, 1, 2], [0, 1, 0]), "b": Track([1, 3], [5, 6])})
    assert seq.times.tolist() == [0, 1, 2, 3]
    assert seq.channels["b"].index.tolist() == [1, 3]
    assert seq.track("b").times.tolist() == [1, 3]
    sampled = seq.sample([0, 1, 2, 3])
    assert sampled[:, 0].tolist() == [0, 1, 0, 0] and sampled[:, 1].tolist() == [5, 5, 5.5, 6]
    with pytest.raises(EditError, match="no track"):
        seq.sample([0], ["zzz"])


class Pendulum:
    dofs = ["swing", "drift"]

    def __init__(self, velocities):
        self.velocities = velocities
        self.steps = []

    def step(self, t, dt, inputs):
        self.steps.append(dt)
        values = np.array([np.sin(3 * t), 0.5 * t])
        if self.velocities:
            return values, np.array([3 * np.cos(3 * t), 0.5])
        return values


@pytest.mark.parametrize("velocities", [True, False])
def test_record_samples_values_and_velocities(velocities):
    source = Pendulum(velocities)
    seq = record(source, duration=2.0, rate=100)
    assert seq.times.size == 201 and seq.rate == 100
    assert source.steps[0] == 0.0 and all(dt == pytest.approx(0.01) for dt in source.steps[1:])
    swing = seq.track("swing")
    assert np.all(swing.modes == SlopeMode.FREE)
    t = np.linspace(0, 2, 1001)
    assert np.allclose(swing(t), np.sin(3 * t), atol=1e-6 if velocities else 1e-4)
    assert np.allclose(swing.slopes, 3 * np.cos(3 * seq.times), atol=1e-12 if velocities else 2e-3)


def test_record_refuses_bad_rates():
    with pytest.raises(ParameterError, match="rate"):
        record(Pendulum(True), 1.0, rate=0)


def test_written_files_get_ordinary_permissions(tmp_path):
    import os
    from trackcore.formats.atomic import atomic_writer
    path = tmp_path / "take.trk"
    umask = os.umask(0o022)
    try:
        with atomic_writer(path) as handle:
            handle.write(b"new")
        assert path.stat().st_mode & 0o777 == 0o644  # as open() would make it, not mkstemp's 0600
        path.chmod(0o640)
        with atomic_writer(path) as handle:
            handle.write(b"again")
        assert path.stat().st_mode & 0o777 == 0o640  # a replaced file keeps its permissions
    finally:
        os.umask(umask)
