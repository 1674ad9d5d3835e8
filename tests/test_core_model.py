"""The model is immutable: Tracks, Channels and Sequences keep copies, refuse changes, and carry plain metadata."""

import copy
import json
import pickle
from dataclasses import FrozenInstanceError, replace

import msgpack
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackcore.cli import main
from trackcore.errors import EditError, FormatError, HierarchyError, ParameterError
from trackcore.figure import humanoid
from trackcore.formats import native
from trackcore.hierarchy import ROTATIONAL, Group, Hierarchy, Node, NodeType
from trackcore.sequence import Channel, Motion, Sequence, dof_values, frame_count, frame_times
from trackcore.track import SlopeMode, Track

finite = st.floats(-1e3, 1e3)


@given(st.lists(st.tuples(st.floats(0.01, 1.0), finite, finite), min_size=2, max_size=20), finite)
@settings(max_examples=50, deadline=None)
def test_a_track_keeps_copies_of_the_callers_arrays(keys, changed):
    times = np.cumsum([k[0] for k in keys])
    values, slopes = np.array([k[1] for k in keys]), np.array([k[2] for k in keys])
    modes = np.full(times.size, SlopeMode.FREE, np.int8)
    track = Track(times, values, slopes, modes)
    query = np.linspace(times[0] - 1, times[-1] + 1, 50)
    before = track(query), track.derivative(query)
    kept = track.times.copy(), track.values.copy(), track.slopes.copy()
    for array in (times, values, slopes):
        array[:] = changed
    modes[:] = SlopeMode.STEPPED
    assert np.array_equal(track(query), before[0]) and np.array_equal(track.derivative(query), before[1])
    assert all(np.array_equal(a, b) for a, b in zip((track.times, track.values, track.slopes), kept))
    assert np.all(track.modes == SlopeMode.FREE)


def test_a_tracks_arrays_refuse_changes():
    track = Track([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
    for array in (track.times, track.values, track.slopes, track.modes):
        with pytest.raises(ValueError):
            array[0] = 5


def test_a_sequence_keeps_copies_of_the_callers_frames():
    times, values = np.arange(5) / 10, np.arange(10, dtype=float).reshape(5, 2)
    velocities = np.ones((5, 2))
    sequence = Sequence.from_frames(times, ["a", "b"], values, velocities, rate=10)
    query = np.linspace(0, 0.4, 17)
    sampled, track = sequence.sample(query), sequence.track("a")(query)
    times[:], values[:], velocities[:] = 7.0, -1.0, 3.0
    assert np.array_equal(sequence.sample(query), sampled)
    assert np.array_equal(sequence.track("a")(query), track)
    assert np.array_equal(sequence.times, np.arange(5) / 10)


def test_a_channel_keeps_copies_and_refuses_changes():
    values = np.array([1.0, 2.0])
    channel = Channel(np.array([0, 1]), values, np.zeros(2), np.zeros(2, np.int8))
    values[0] = 9.0
    assert channel.values.tolist() == [1.0, 2.0]
    for array in (channel.index, channel.values, channel.slopes, channel.modes):
        with pytest.raises(ValueError):
            array[0] = 1
    with pytest.raises(FrozenInstanceError):
        channel.values = np.zeros(2)
    with pytest.raises(EditError, match="differ in length"):
        Channel([0, 1], [1.0], [0.0, 0.0], [0, 0])


def test_a_read_only_view_of_a_writable_array_is_copied_and_the_models_own_arrays_are_shared():
    times, values = np.arange(4.0), np.arange(8.0).reshape(4, 2)
    looks_frozen = [np.arange(4.0).view(), values.T[0], np.broadcast_to(np.arange(4.0), (4,))]
    for view in looks_frozen:
        view.flags.writeable = False  # read-only, but its memory is an array anyone can still write
    channel = Channel(np.arange(4), looks_frozen[0], looks_frozen[1], np.zeros(4, np.int8))
    sequence = Sequence(looks_frozen[2], {"a": channel})
    for kept, view in zip((channel.values, channel.slopes, sequence.times), looks_frozen):
        assert not np.shares_memory(kept, view) and not kept.flags.writeable
    values[:] = -1.0
    assert sequence.sample([1.5]).item() == channel.values.mean() and channel.slopes.tolist() == [0, 2, 4, 6]
    again = Sequence(sequence.times, sequence.channels)  # the model's own arrays: nothing is copied again
    assert again.times is sequence.times and again.channels["a"] is channel
    moved = Channel(channel.index, channel.values, channel.slopes, channel.modes, 0.5)
    assert all(getattr(moved, name) is getattr(channel, name) for name in ("index", "values", "slopes", "modes"))
    track = Track([0.0, 1.0, 3.0], [1.0, 2.0, 0.0], [0.0, 1.0, 0.0])
    merged = Sequence.from_tracks({"a": track}).channels["a"]
    assert merged.values is track.values and merged.slopes is track.slopes and merged.modes is track.modes


def test_a_sequence_refuses_every_change_in_place():
    sequence = Sequence.from_frames([0.0, 0.5, 1.0], ["a"], [[0.0], [1.0], [0.0]], rate=2, meta={"take": [1, 2]})
    with pytest.raises(ValueError):
        sequence.times[0] = -1.0
    with pytest.raises(TypeError):
        sequence.channels["b"] = sequence.channels["a"]
    with pytest.raises(AttributeError, match="read-only"):
        sequence.rate = 100.0
    with pytest.raises(AttributeError, match="read-only"):
        del sequence.times
    with pytest.raises(TypeError, match="read-only"):
        sequence.meta["take"] = 3
    with pytest.raises(TypeError, match="read-only"):
        sequence.meta["take"].append(3)
    assert not hasattr(sequence, "changed")


def test_an_edit_returns_a_new_sequence_whose_sample_and_track_agree():
    sequence = Sequence.from_frames(np.arange(6) / 5, ["a"], np.arange(6.0)[:, None] ** 2)
    query = np.linspace(0, 1, 23)
    original = sequence.sample(query)[:, 0]
    edited = sequence.replace(channels={"a": replace(sequence.channel("a"), values=np.zeros(6))})
    assert np.allclose(edited.sample(query)[:, 0], edited.track("a")(query), rtol=0, atol=1e-12)
    assert np.allclose(edited.sample(query), 0.0) and not np.allclose(original, 0.0)
    assert np.array_equal(sequence.sample(query)[:, 0], original)
    assert np.allclose(sequence.track("a")(query), original, rtol=0, atol=1e-12)


def test_metadata_is_plain_data_or_refused_when_built():
    class Live:
        pass

    with pytest.raises(EditError, match=r"sequence meta\['takes'\]\[1\]: a Live is not plain data"):
        Sequence.from_frames([0.0], ["a"], [[1.0]], meta={"takes": [1, Live()]})
    with pytest.raises(EditError, match=r"motion meta\['other'\]: a Sequence is not plain data"):
        Motion(humanoid(), Sequence.from_frames([0.0], ["a"], [[1.0]]),
               meta={"other": Sequence.from_frames([0.0], ["a"], [[1.0]])})
    with pytest.raises(EditError, match="key 3 is not a string"):
        Motion(None, Sequence.from_frames([0.0], ["a"], [[1.0]]), meta={3: "x"})
    meta = Sequence.from_frames([0.0], ["a"], [[1.0]], meta={"n": np.int64(3), "v": np.arange(2.0)}).meta
    assert meta == {"n": 3, "v": [0.0, 1.0]} and type(meta["n"]) is int
    assert json.loads(json.dumps(meta)) == meta == msgpack.unpackb(msgpack.packb(meta))
    assert pickle.loads(pickle.dumps(meta)) == meta and copy.deepcopy(meta) == meta


def _two_takes(path):
    first = Sequence.from_frames(np.arange(4) / 4, ["a"], np.arange(4.0)[:, None], rate=4, meta={"take": 1})
    second = Sequence.from_frames(np.arange(3) / 2, ["a"], -np.arange(3.0)[:, None], rate=2, meta={"take": 2})
    figure = humanoid()
    native.write(path, Motion(figure, first, meta={"note": "two takes"}), extra_sequences=[second])
    return first, second


def test_a_trk_with_further_sequences_is_read_and_written_again(tmp_path):
    first, second = _two_takes(tmp_path / "takes.trk")
    motion = native.read(tmp_path / "takes.trk")
    assert "extra_sequences" not in motion.meta and len(motion.extra_sequences) == 1
    native.write(tmp_path / "again.trk", motion)
    again = native.read(tmp_path / "again.trk")
    assert again.meta == {"note": "two takes"}
    for ours, theirs in zip((again.sequence, *again.extra_sequences), (first, second)):
        assert np.array_equal(ours.times, theirs.times) and ours.meta == theirs.meta
        assert np.array_equal(ours.channel("a").values, theirs.channel("a").values)


def test_track_convert_writes_a_multi_sequence_trk_again(tmp_path, capsys):
    _two_takes(tmp_path / "takes.trk")
    assert main(["convert", str(tmp_path / "takes.trk"), str(tmp_path / "copy.trk")]) == 0
    assert len(native.read(tmp_path / "copy.trk").extra_sequences) == 1
    assert "Traceback" not in capsys.readouterr().err


def test_a_trk_whose_meta_is_not_plain_data_is_a_format_error(tmp_path):
    path = tmp_path / "odd.trk"
    _two_takes(path)
    payload = msgpack.unpackb(path.read_bytes(), strict_map_key=False)
    payload["meta"] = {1: "an integer key"}
    path.write_bytes(msgpack.packb(payload, use_bin_type=True))
    with pytest.raises(FormatError, match="odd.trk.*key 1 is not a string"):
        native.read(path)
    payload["meta"] = ["not", "a", "map"]
    path.write_bytes(msgpack.packb(payload, use_bin_type=True))
    with pytest.raises(FormatError, match="expected a map"):
        native.read(path)


@pytest.mark.parametrize("duration, rate, frames", [(2751 / 120, 120, 2752), (2.0, 100, 201), (0.0, 30, 1),
                                                    (1.0 - 1e-9, 10, 11), (1.0 - 1e-3, 10, 10), (0.5, 3, 2)])
def test_one_frame_count_for_every_sampling(duration, rate, frames):
    assert frame_count(duration, rate) == frames
    assert frame_times(0.25, duration, rate).size == frames
    sequence = Sequence.from_frames([0.25, 0.25 + duration] if duration else [0.25], ["a"],
                                    [[0.0], [1.0]] if duration else [[0.0]], rate=rate)
    assert sequence.frame_times().size == frames


@pytest.mark.parametrize("rate", [0, -1.0, float("nan"), float("inf"), "100", True])
def test_a_rate_is_a_positive_finite_number_of_hz(rate):
    with pytest.raises(ParameterError, match="positive finite number of Hz"):
        frame_count(1.0, rate)


def test_a_dof_without_a_track_holds_its_rest_value():
    figure = humanoid()
    knee = figure.dofs.index("l_knee.flexion")
    sequence = Sequence.from_frames([0.0, 1.0], ["l_knee.flexion", "speed"], [[0.2, 1.0], [0.4, 1.0]])
    values = dof_values(figure, sequence, [0.0, 0.5, 1.0])
    velocities = dof_values(figure, sequence, [0.0, 0.5, 1.0], derivative=True)
    others = np.delete(np.arange(len(figure.dofs)), knee)
    assert np.allclose(values[:, knee], [0.2, 0.3, 0.4]) and np.allclose(velocities[:, knee], 0.2)
    assert np.array_equal(values[:, others], np.tile(figure.rest_pose[others], (3, 1)))
    assert np.array_equal(velocities[:, others], np.zeros((3, others.size)))


def _skeleton():
    transform = np.eye(4)
    transform[:3, 3] = (0.0, 0.1, 0.0)
    mesh = {"vertices": np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float), "faces": np.array([[0, 1, 2]])}
    nodes = [Node("hips", offset=[0.0, 1.0, 0.0]), Node("hips.y", NodeType.JOINT, "hips", axis=np.array([0, 1, 0]),
                                                         kind=ROTATIONAL, limits=[-1, 1]),
             Node("prop", NodeType.FREE, "hips.y", transform=transform),
             Node("skin", NodeType.FIGURE, "hips.y", mesh=mesh),
             Node("eye", NodeType.CAMERA, "hips.y", camera={"projection": "perspective", "fov": 60})]
    group = Group("hips", [0, 1], 1, {"channels": ["Yrotation"]})
    return Hierarchy(nodes, [group], name="skeleton"), transform, mesh


def test_the_skeleton_keeps_copies_of_the_callers_arrays():
    figure, transform, mesh = _skeleton()
    rest = figure.rest.copy()
    transform[:3, 3], mesh["vertices"][:] = 5.0, 7.0
    assert np.array_equal(figure.node("prop").transform[:3, 3], [0.0, 0.1, 0.0])
    assert figure.node("skin").mesh["vertices"].max() == 1.0 and np.array_equal(figure.rest, rest)
    hips, joint = figure.node("hips"), figure.node("hips.y")
    assert hips.offset == (0.0, 1.0, 0.0) and joint.axis == (0.0, 1.0, 0.0) and joint.limits == (-1.0, 1.0)
    assert all(type(x) is float for x in (*hips.offset, *joint.axis, *joint.limits))


def test_the_skeleton_refuses_every_change_in_place():
    figure, _, _ = _skeleton()
    node, group = figure.node("hips.y"), figure.group("hips")
    for thing, name in ((node, "offset"), (node, "limits"), (group, "frame"), (group, "nodes")):
        with pytest.raises(FrozenInstanceError):
            setattr(thing, name, None)
    for array in (figure.node("prop").transform, figure.node("skin").mesh["vertices"]):
        with pytest.raises(ValueError):
            array[0, 0] = 3.0
    for mapping, key in ((figure.node("skin").mesh, "faces"), (figure.node("eye").camera, "fov"),
                         (group.meta, "channels")):
        with pytest.raises(TypeError, match="read-only"):
            mapping[key] = None
    with pytest.raises(TypeError, match="read-only"):
        group.meta["channels"].append("Xrotation")
    assert group.nodes == (0, 1)
    for name in ("name", "nodes", "dof_position", "parent"):
        with pytest.raises(AttributeError, match="read-only"):
            setattr(figure, name, None)
    with pytest.raises(AttributeError, match="read-only"):
        del figure.units


def test_a_changed_node_is_a_new_node_and_the_old_one_is_left_as_it_was():
    figure, _, _ = _skeleton()
    joint = figure.node("hips.y")
    wider = joint.replace(limits=(-2, 2))
    assert wider.limits == (-2.0, 2.0) and joint.limits == (-1.0, 1.0) and wider.axis == joint.axis
    nodes = [wider if n.name == "hips.y" else n for n in figure.nodes]
    again = Hierarchy(nodes, [figure.group("hips").replace(meta={})], name="skeleton")
    assert again.limits.tolist() == [[-2.0, 2.0]] and figure.limits.tolist() == [[-1.0, 1.0]]
    assert again.group("hips").meta == {} and figure.group("hips").meta == {"channels": ["Yrotation"]}
    with pytest.raises(HierarchyError, match="offset must be 3 numbers"):
        joint.replace(offset=(1.0, 2.0))
    with pytest.raises(EditError, match=r"CAMERA 'eye'\['lens'\]: a object is not plain data"):
        figure.node("eye").replace(camera={"lens": object()})
    with pytest.raises(EditError, match=r"group 'hips' meta\['x'\]"):
        Group("hips", [0, 1], 1, {"x": object()})


def test_a_skeleton_pickles_to_the_same_skeleton():
    figure = humanoid()
    again = pickle.loads(pickle.dumps(figure))
    assert again.layout() == figure.layout() and again.joint_names == figure.joint_names
    assert again.meta == figure.meta and again.group("l_knee").nodes == figure.group("l_knee").nodes
    with pytest.raises(AttributeError, match="read-only"):
        again.name = "copy"
