"""The studio's server side without a browser: operations against the verbs, history, files, bad requests.

Every tool the page can run is compared key for key with the `track` verb given the same
numbers (run in this process through `trackcore.cli.main`), so the studio and the command
line can never drift apart.
"""

import asyncio
import json

import msgpack
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from studio_helpers import assert_same_keys, keys, short_motion, sparse_motion, write
from trackcore import edit, formats
from trackcore.cli import main
from trackcore.errors import EditError, FormatError, ParameterError, TrackError
from trackcore.euler import euler_filter
from trackcore.nodes.studio import operations, protocol, scoped
from trackcore.nodes.studio.history import History
from trackcore.nodes.studio.server import Page, Studio
from trackcore.nodes.studio.session import Session, recover
from trackcore.sequence import Sequence
from trackcore.track import Track


@pytest.fixture(scope="module")
def clip(bvh_dir, tmp_path_factory):
    """A 2 s piece of the CMU clip as .trk (every frame keyed) and its compressed version."""
    folder = tmp_path_factory.mktemp("studio")
    return write(folder / "short.trk", short_motion(bvh_dir)), write(folder / "sparse.trk", sparse_motion(bvh_dir))


@pytest.fixture(scope="module")
def sparse_read(clip):
    """The compressed clip's path and its motion, read once."""
    return clip[1], formats.read(clip[1])


def cli(*args):
    """What `track ARGS` writes (its output is the argument named out*.trk)."""
    assert main([str(a) for a in args]) == 0
    return formats.read(next(a for a in args if getattr(a, "name", "").startswith("out"))).sequence


def apply(session, op, **fields):
    """Run one operation as the server does, and make it the current step."""
    result = operations.EDITS[op](session, session.sequence, {"op": op, **fields})
    session.history.push(result.label, result.sequence, result.originals)
    return result


# -- the same numbers give the same keys as the verbs --------------------------------------------------

@pytest.mark.parametrize("mode, extra", [
    ("single", {}), ("shift", {"side": "before"}), ("shift", {"side": "after"}),
    ("squeeze-stretch", {"left": 0.25, "right": 1.75}), ("squeeze-stretch", {})])
def test_retime_equals_track_retime(clip, tmp_path, mode, extra):
    sparse = clip[1]
    session = Session.open(sparse)
    name = "LeftLeg.Xrotation"
    times = keys(session.sequence, name)[0]
    at = float(times[len(times) // 2])
    to = float(at + 0.4 * (times[len(times) // 2 + 1] - at))
    apply(session, "retime", mode=mode, at=at, to=to, dofs=[name] if mode == "single" else None, **extra)
    args = ["retime", sparse, tmp_path / "out.trk", "--mode", mode, "--at", repr(at), "--to", repr(to)]
    args += ["--dofs", name] if mode == "single" else []
    for option, value in extra.items():
        args += [f"--{option}", value if isinstance(value, str) else repr(value)]
    assert_same_keys(session.sequence, cli(*args))
    assert session.dirty and session.history.labels()[-1] == f"retime {mode}"


@pytest.mark.parametrize("tolerance, metric", [("1%", "position"), ("0.5", "max")])
def test_compress_equals_track_compress(clip, tmp_path, tolerance, metric):
    session = Session.open(clip[0])
    result = apply(session, "compress", tolerance=tolerance, metric=metric)
    expected = cli("compress", clip[0], tmp_path / "out.trk", "--tolerance", tolerance, "--metric", metric)
    assert_same_keys(session.sequence, expected)
    assert result.summary["keys_after"] == expected.key_count() < result.summary["keys_before"]
    dropped = [n for n in expected.names if expected.channels[n].index.size < 240]
    assert sorted(result.originals) == sorted(dropped)  # what the curve editor draws under them
    t, v = result.originals[dropped[0]]
    assert np.array_equal(v, session.history.steps[0].sequence.channels[dropped[0]].values) and t.size == 240


def test_correct_equals_track_correct(clip, tmp_path):
    session = Session.open(clip[0])
    result = apply(session, "correct", constraints=[{"kind": "floor", "height": 1.5},
                                                    {"kind": "sphere", "center": [8, 2, 10], "radius": 1.5}],
                   effectors=["LeftFoot", "LeftToeBase.end"], thickness=0.5)
    expected = cli("correct", clip[0], tmp_path / "out.trk", "--floor", "1.5", "--sphere", "8,2,10,1.5",
                   "--thickness", "0.5", "--effectors", "LeftFoot,LeftToeBase.end")
    assert_same_keys(session.sequence, expected)
    before, after = result.summary["before"], result.summary["after"]
    assert before["violating_frames"] > 0 and after["violating_frames"] == 0
    assert after["deepest_penetration_units"] < before["deepest_penetration_units"]


def test_concat_blend_and_euler_equal_the_core(clip, tmp_path):
    short, sparse = clip
    session = Session.open(short)
    apply(session, "concat", file=str(sparse), mode="relative", delay=0.1)
    assert_same_keys(session.sequence, cli("concat", short, sparse, tmp_path / "out-c.trk", "--mode", "relative",
                                           "--delay", "0.1"))
    session = Session.open(short)
    apply(session, "blend", file=str(sparse), start=1.0, end=1.5)
    assert_same_keys(session.sequence, cli("blend", short, sparse, tmp_path / "out-b.trk", "--overlap", "1.0:1.5"))
    apply(session, "euler")
    assert_same_keys(session.sequence, euler_filter(session.history.steps[-2].sequence, session.hierarchy))
    assert session.history.labels() == ["open", "blend absolute", "Euler filter"]
    session = Session.open(short)
    apply(session, "blend", file=str(sparse), start=0.5, end=1.25, mode="relative", tolerance=0.05)
    assert_same_keys(session.sequence, cli("blend", short, sparse, tmp_path / "out-r.trk", "--overlap", "0.5:1.25",
                                           "--mode", "relative", "--tolerance", "0.05"))


def test_key_edits_by_index_equal_the_core_edits_at_that_instant(clip):
    session = Session.open(clip[1])
    name = "RightUpLeg.Xrotation"
    t = keys(session.sequence, name)[0]
    start = session.sequence
    apply(session, "set_value", keys=[{"dof": name, "index": 2, "value": 0.25}])
    apply(session, "set_slope", dof=name, index=3, slope=-1.5)
    apply(session, "set_mode", keys=[{"dof": name, "index": 1}, {"dof": "Hips.Xrotation", "index": 0}], mode="stepped")
    apply(session, "insert", dofs=[name, "Head.Xrotation"], at=0.123)
    apply(session, "remove", keys=[{"dof": name, "index": 4}])
    expected = edit.set_value(start, t[2], {name: 0.25}, [name])
    expected = edit.set_slope(expected, t[3], -1.5, [name])
    expected = edit.set_mode(expected, t[1], "stepped", [name])
    expected = edit.set_mode(expected, start.times[start.channels["Hips.Xrotation"].index[0]], "stepped",
                             ["Hips.Xrotation"])
    expected = edit.insert_key(expected, 0.123, [name, "Head.Xrotation"])
    expected = edit.remove_key(expected, keys(expected, name)[0][4], [name])
    assert_same_keys(session.sequence, expected)
    assert session.history.labels()[1:] == ["move key", "slope", "slope mode stepped", "insert keys (2)",
                                            "remove key"]


# -- scoped edits are the whole-sequence edits ---------------------------------------------------------

@st.composite
def sequences(draw):
    tracks = {}
    for name in ("a", "b", "c"):
        count = draw(st.integers(2, 7))
        gaps = draw(st.lists(st.sampled_from([0.05, 0.1, 0.25, 0.3]), min_size=count - 1, max_size=count - 1))
        times = np.round(np.concatenate([[0.0], np.cumsum(gaps)]), 6)
        values = draw(st.lists(st.floats(-3, 3), min_size=count, max_size=count))
        modes = draw(st.lists(st.integers(0, 5), min_size=count, max_size=count))
        slopes = draw(st.lists(st.floats(-3, 3), min_size=count, max_size=count))
        tracks[name] = Track(times, values, slopes, modes)
    return Sequence.from_tracks(tracks, rate=20.0)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sequences(), st.data())
def test_an_edit_on_some_tracks_equals_the_same_edit_on_the_whole_sequence(sequence, data):
    names = data.draw(st.lists(st.sampled_from(sequence.names), min_size=1, max_size=2, unique=True))
    instants = sequence.times[sequence.channels[names[0]].index]
    at = float(data.draw(st.sampled_from(list(instants))))
    function, args = data.draw(st.sampled_from([
        (edit.set_value, (0.5,)), (edit.set_slope, (-2.0,)), (edit.set_mode, ("linear",)),
        (edit.remove_key, ()), (edit.insert_key, ())]))
    if function is edit.insert_key:
        at += 0.025
    try:
        expected = function(sequence, at, *args, dofs=names)
    except EditError:
        with pytest.raises(EditError):
            scoped.on_tracks(sequence, names, function, at, *args)
        return
    got = scoped.on_tracks(sequence, names, function, at, *args)
    assert_same_keys(got, expected)
    if np.array_equal(got.times, sequence.times):  # the same instants: untouched tracks are shared, not copied
        assert all(got.channels[n] is sequence.channels[n] for n in sequence.names if n not in names)


def _page_tracks(sent):
    """A page's tracks from ``studio/`` arrays: name -> (times, values, slopes, modes)."""
    return {name: tuple(np.frombuffer(arrays[k], dtype) for k, dtype in zip("tvsm", ("<f8", "<f8", "<f8", "i1")))
            for name, arrays in sent.items()}


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sequences(), st.data())
def test_an_update_sends_exactly_the_tracks_that_changed_and_they_rebuild_the_new_keys(sequence, data):
    names = data.draw(st.lists(st.sampled_from(sequence.names), min_size=1, max_size=2, unique=True))
    at = float(data.draw(st.sampled_from(list(sequence.times[sequence.channels[names[0]].index]))))
    function, args = data.draw(st.sampled_from([
        (edit.set_value, (0.5,)), (edit.set_slope, (-2.0,)), (edit.set_mode, ("linear",)),
        (edit.remove_key, ()), (edit.insert_key, ()), (edit.move_key, (at + 0.01,))]))
    try:
        edited = scoped.on_tracks(sequence, names, function, at + (0.025 if function is edit.insert_key else 0.0),
                                  *args)
    except EditError:
        return
    rebuilt = Sequence.from_tracks({n: Track(*keys(edited, n)) for n in edited.names}, rate=edited.rate)
    for new in (edited, rebuilt):  # the edit's own step (untouched Channels shared) and equal keys built anew
        tracks, removed = protocol.changes(sequence, new, {}, {})
        page = _page_tracks(protocol.tracks(sequence, sequence.names, {}))
        for name, arrays in tracks.items():  # what the page does with an update: a patch replaces keys from "at"
            got = _page_tracks({name: arrays})[name]
            if "at" in arrays:
                first = arrays["at"]
                got = tuple(np.concatenate([old[:first], part, old[first + part.size:]])
                            for old, part in zip(page[name], got))
            page[name] = got
        assert removed == []
        differ = [n for n in new.names
                  if any(not np.array_equal(x, y) for x, y in zip(keys(sequence, n), keys(new, n)))]
        assert sorted(tracks) == sorted(differ)
        for name in new.names:
            assert all(np.array_equal(x, y) for x, y in zip(page[name], keys(new, name))), name
    kept = Sequence.from_tracks({n: Track(*keys(sequence, n)) for n in sequence.names[1:]}, rate=sequence.rate)
    originals = {sequence.names[1]: keys(sequence, sequence.names[1])[:2]}
    tracks, removed = protocol.changes(sequence, kept, {}, originals)
    assert removed == [sequence.names[0]] and list(tracks) == [sequence.names[1]] and "o" in tracks[sequence.names[1]]


# -- history ------------------------------------------------------------------------------------------

def test_history_steps_labels_merges_and_the_saved_mark():
    seqs = [object() for _ in range(5)]
    history = History("open", _sequence(0.0), budget=1 << 30)
    history.push("move key", _sequence(1.0), merge="drag-1")
    history.push("move key", _sequence(2.0), merge="drag-1")  # the same drag: one step
    assert history.labels() == ["open", "move key"] and history.sequence.channels["x"].values[0] == 2.0
    assert history.before("drag-1") is history.steps[0] and history.before("other") is history.current
    history.push("slope", _sequence(3.0))
    assert history.dirty and history.undo() and history.undo() and not history.undo()
    assert not history.dirty and history.sequence.channels["x"].values[0] == 0.0
    history.redo()
    history.mark_saved()
    assert not history.dirty
    history.push("insert key", _sequence(4.0))  # a new branch drops the redo step
    assert history.labels() == ["open", "move key", "insert key"] and not history.redo()
    assert history.dirty and history.go(1) and not history.dirty and not history.go(7)
    assert len(seqs) == 5


def test_history_keeps_what_fits_its_budget_and_counts_shared_arrays_once():
    base = _sequence(0.0, size=1000)
    history = History("open", base, budget=10 * base.channels["x"].values.nbytes)
    for k in range(40):
        history.push("move key", _sequence(float(k + 1), size=1000))
    assert history.dropped > 0 and history.nbytes() <= history.budget + 4 * base.channels["x"].values.nbytes
    assert history.sequence.channels["x"].values[0] == 40.0 and history.labels()[-1] == "move key"
    while history.undo():
        pass
    assert history.sequence.channels["x"].values[0] == float(history.dropped)  # the oldest steps went first
    shared = History("open", base, budget=1 << 30)
    same = Sequence(base.times, dict(base.channels), base.rate)
    shared.push("nothing", same)
    copied = 0 if same.times is base.times else same.times.nbytes  # the channels are the same objects
    assert shared.nbytes() == History("open", base, budget=1 << 30).nbytes() + copied


def _sequence(value, size=3):
    times = np.arange(size) / 10.0
    return Sequence.from_tracks({"x": Track(times, np.full(size, value))})


# -- files --------------------------------------------------------------------------------------------

def test_save_writes_through_the_core_and_never_replaces_another_file_unasked(clip, tmp_path):
    opened = write(tmp_path / "walk.trk", formats.read(clip[1]))
    other = write(tmp_path / "other.trk", formats.read(clip[0]))
    session = Session.open(opened)
    apply(session, "set_value", keys=[{"dof": "Hips.Yposition", "index": 1, "value": 20.0}])
    assert formats.read(opened).sequence.channels["Hips.Yposition"].values[1] != 20.0  # not yet saved
    with pytest.raises(FormatError, match="exists already"):
        session.save(other)
    assert session.save() == opened and not session.dirty
    assert formats.read(opened).sequence.channels["Hips.Yposition"].values[1] == 20.0
    assert session.save(tmp_path / "copy.bvh") == tmp_path / "copy.bvh" and session.path == tmp_path / "copy.bvh"
    session.save(other, overwrite=True)
    assert_same_keys(formats.read(other).sequence, session.sequence)
    session.save(tmp_path / "export.csv")  # an export: the open file stays the .trk
    assert session.path == other
    with pytest.raises(FormatError, match="write"):
        session.save(tmp_path / "notes.txt")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["copy.bvh", "export.csv", "other.trk", "walk.trk"]


def test_unsaved_changes_are_kept_beside_the_file_when_the_studio_stops(clip, tmp_path):
    opened = write(tmp_path / "walk.trk", formats.read(clip[1]))
    session = Session.open(opened)
    apply(session, "remove", keys=[{"dof": "Hips.Xrotation", "index": 1}])
    kept = recover(session)
    assert kept.parent == tmp_path and kept.name.startswith("walk.unsaved-") and kept.suffix == ".trk"
    assert_same_keys(formats.read(kept).sequence, session.sequence)
    assert formats.read(opened).sequence.key_count() == session.sequence.key_count() + 1


def test_an_empty_studio_keys_the_humanoid_from_its_rest_pose(humanoid):
    session = Session.empty(humanoid)
    assert session.sequence.names == [] and session.path is None
    apply(session, "insert", dofs=["l_knee.flexion", "r_knee.flexion"], at=0.5)
    apply(session, "insert", dofs=["l_knee.flexion"], at=1.0)
    assert session.sequence.names == ["l_knee.flexion", "r_knee.flexion"]
    assert keys(session.sequence, "l_knee.flexion")[0].tolist() == [0.5, 1.0]
    with pytest.raises(FormatError, match="Save As"):
        session.save()


def test_record_keys_the_dofs_both_figures_have_and_names_both_figures_when_none_match(clip, humanoid):
    from trackcore.nodes.studio.live import recordable
    from trackcore.nodes.studio.operations import OperationError

    motion = formats.read(clip[0])
    with pytest.raises(OperationError) as refused:
        recordable("walking", humanoid.dofs, "studio", motion.hierarchy.dofs)
    said = str(refused.value)
    assert "cannot record walking into studio" in said and humanoid.dofs[0] in said
    assert motion.hierarchy.dofs[0] in said and f"({len(humanoid.dofs)} DOFs)" in said
    names, left_out = recordable("ik", ["r_elbow.flexion", "tail.x", "r_hand.x"], "studio", humanoid.dofs)
    assert names == ["r_elbow.flexion"] and left_out == ["tail.x", "r_hand.x"]


# -- requests the page should not have sent -----------------------------------------------------------

def test_a_joint_map_renames_a_bus_figures_dofs_and_names_what_it_cannot_rename(humanoid):
    from trackcore.bus import messages
    from trackcore.nodes.studio.live import recordable, renamed_dofs
    from trackcore.nodes.studio.operations import OperationError

    skeleton = messages.skeleton("walking", humanoid, 50.0)
    assert renamed_dofs("walking", skeleton, None) == list(humanoid.dofs)
    dofs = renamed_dofs("walking", skeleton, {"l_knee": "LeftKnee", "pelvis": "Hips"})
    assert dofs == [d.replace("l_knee.", "LeftKnee.").replace("pelvis.", "Hips.") for d in humanoid.dofs]
    assert recordable("walking", dofs, "studio", ["LeftKnee.flexion", "Hips.ty"], mapped=True)[0] == [
        "Hips.ty", "LeftKnee.flexion"]
    with pytest.raises(ParameterError, match="joint map: 'walking' has no joint 'LeftKnee'"):
        renamed_dofs("walking", skeleton, {"LeftKnee": "l_knee"})
    with pytest.raises(ParameterError, match="'walking' would have two DOFs named 'r_knee.flexion'"):
        renamed_dofs("walking", skeleton, {"l_knee": "r_knee"})
    with pytest.raises(OperationError, match="rename its joints with `track studio --map FILE`"):
        recordable("walking", humanoid.dofs, "studio", ["Hips.ty"])


def run_requests(session, texts):
    """Feed raw request texts to a studio; return the studio and the frames sent back, decoded."""
    studio = Studio(session, "studio")
    page = Page(1, None)
    studio.pages.add(page)

    async def feed():
        for text in texts:
            await studio.handle(page, text)

    asyncio.run(feed())
    out = []
    for frame in page.outbox._slots.values():
        topic, _, body = frame.partition(b"\0")
        out.append((topic.decode(), msgpack.unpackb(body)))
    return studio, out


BAD = [
    "", "not json", "[1, 2]", json.dumps({"op": 3}), json.dumps({"op": "explode"}),
    json.dumps({"op": "set_value"}), json.dumps({"op": "set_value", "keys": "all"}),
    json.dumps({"op": "set_value", "keys": [{"dof": "Hips.Xrotation", "index": 1e9, "value": 1}]}),
    json.dumps({"op": "set_value", "keys": [{"dof": "Hips.Xrotation", "index": True, "value": 1}]}),
    json.dumps({"op": "set_value", "keys": [{"dof": "../../etc/passwd", "index": 0, "value": 1}]}),
    '{"op": "set_value", "keys": [{"dof": "Hips.Xrotation", "index": 0, "value": NaN}]}',
    json.dumps({"op": "set_slope", "dof": "Hips.Xrotation", "index": 0, "slope": "steep"}),
    json.dumps({"op": "set_mode", "keys": [{"dof": "Hips.Xrotation", "index": 0}], "mode": "wobbly"}),
    json.dumps({"op": "remove", "keys": [{"dof": "Hips.Xrotation", "index": -1}]}),
    json.dumps({"op": "retime", "mode": "single", "at": 0.5, "to": 99.0}),
    json.dumps({"op": "retime", "mode": "warp", "at": 0.5, "to": 1.0}),
    json.dumps({"op": "compress", "tolerance": "lots"}), json.dumps({"op": "compress", "tolerance": [1]}),
    json.dumps({"op": "correct", "constraints": [{"kind": "floor"}], "effectors": ["nobody"]}),
    json.dumps({"op": "correct", "constraints": [{"kind": "plane", "point": [0, 0], "normal": [0, 1, 0]}],
                "effectors": ["LeftFoot"]}),
    json.dumps({"op": "concat", "file": "/etc/passwd"}), json.dumps({"op": "blend", "file": None}),
    json.dumps({"op": "open", "path": "missing.bvh"}), json.dumps({"op": "save_as", "path": "x.exe"}),
    json.dumps({"op": "go", "position": "last"}), json.dumps({"op": "redo"}), json.dumps({"op": "apply"}),
    json.dumps({"op": "insert", "dofs": ["Hips.Xrotation"], "at": 0.0}),
]


def test_every_ill_formed_request_gets_an_error_and_changes_nothing(clip):
    session = Session.open(clip[1])
    before = session.sequence
    studio, replies = run_requests(session, BAD)
    assert [topic for topic, _ in replies] == ["studio/error"] * len(BAD)
    assert all(r["message"] and "internal error" not in r["message"] for _, r in replies), replies
    assert session.sequence is before and session.history.labels() == ["open"] and studio.errors == len(BAD)
    assert "no track named '../../etc/passwd'" in [r["message"] for _, r in replies]


json_values = st.recursive(st.none() | st.booleans() | st.integers(-10, 10**6) | st.floats(allow_nan=False)
                           | st.text(max_size=8), lambda inner: st.lists(inner, max_size=3)
                           | st.dictionaries(st.sampled_from(["dof", "index", "value", "at", "to", "mode"]),
                                             inner, max_size=4), max_leaves=8)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.lists(st.fixed_dictionaries({"op": st.sampled_from(sorted(operations.EDITS) + ["undo", "go", "apply"])},
                                      optional={k: json_values for k in ("keys", "dof", "index", "value", "at",
                                                                         "to", "mode", "dofs", "slope", "side")}),
                min_size=1, max_size=4))
def test_random_requests_never_crash_the_server(sparse_read, requests):
    session = Session(sparse_read[1], sparse_read[0])  # a fresh history on the motion read once (it is immutable)
    _, replies = run_requests(session, [json.dumps(r) for r in requests])
    assert len(replies) >= len(requests)
    for topic, fields in replies:
        assert topic in ("studio/error", "studio/update", "studio/result"), (topic, fields)
        assert "internal error" not in fields.get("message", ""), fields


def test_errors_are_track_errors_that_name_the_problem(clip):
    session = Session.open(clip[1])
    with pytest.raises(TrackError, match="must stay strictly between"):
        apply(session, "retime", mode="single", at=float(session.sequence.times[3]), to=99.0, dofs=None)
