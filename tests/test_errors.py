"""One error class per kind of failure: the same check raises the same class wherever it is made."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackcore import edit
from trackcore.bus import wire
from trackcore.compose import blend, concat
from trackcore.compress import compress
from trackcore.correct import coach_trainee
from trackcore.constraints import floor
from trackcore.errors import (DeviceError, EditError, FormatError, HierarchyError, ParameterError, ProtocolError, TrackError,
                              WireError)
from trackcore.figure import humanoid, load_figure
from trackcore.hierarchy import Group, Hierarchy, Node, NodeType
from trackcore.input import InputEvent
from trackcore.kinematics import forward, positions
from trackcore.plot import plot_tracks
from trackcore.sequence import Channel, Motion, Sequence, dof_values, frame_count, frame_times, record
from trackcore.track import Track, parse_mode


@pytest.fixture(scope="module")
def walk():
    figure = humanoid()
    times = np.arange(11) / 10
    values = np.outer(np.sin(times), np.ones(len(figure.dofs))) * 0.1
    return figure, Sequence.from_frames(times, figure.dofs, values, rate=10)


def test_wire_and_device_protocol_errors_are_not_file_format_errors():
    with pytest.raises(WireError) as bad_frame:
        wire.decode(b"frame/x\0\xc1")
    with pytest.raises(WireError) as bad_event:
        InputEvent.from_message({"device": "x", "kind": "explosion"})
    protocol = ProtocolError("a checksum that does not add up", "/dev/ttyS0", 17)
    for error in (bad_frame.value, bad_event.value, protocol):
        assert isinstance(error, TrackError) and not isinstance(error, FormatError)
    assert isinstance(protocol, DeviceError)
    assert bad_event.value.reason == "bad_field"
    assert str(protocol) == "/dev/ttyS0: byte 17: a checksum that does not add up" and protocol.offset == 17


class Still:
    dofs = ["a"]

    def step(self, t, dt, inputs):
        return np.zeros(1)


@pytest.mark.parametrize("rate", [0, -5.0, float("nan")])
def test_a_bad_rate_is_a_parameter_error_everywhere(walk, rate):
    figure, sequence = walk
    for call in (lambda: record(Still(), 1.0, rate), lambda: frame_times(0.0, 1.0, rate),
                 lambda: sequence.frame_times(rate),
                 lambda: coach_trainee(sequence, figure, [floor()], ["l_heel"], rate=rate)):
        with pytest.raises(ParameterError, match="rate"):
            call()


def test_an_unknown_choice_is_a_parameter_error_everywhere(walk):
    _, sequence = walk
    for call in (lambda: parse_mode("bouncy"), lambda: Track([0, 1], [0, 1], modes="bouncy"),
                 lambda: edit.set_mode(sequence, 0.5, "bouncy"), lambda: concat(sequence, sequence, mode="sideways"),
                 lambda: blend(sequence, sequence, 0.2, 0.4, mode="sideways"),
                 lambda: edit.shift_keys(sequence, 0.5, 0.6, side="sideways"),
                 lambda: compress(sequence, 0.01, method="zip")):
        with pytest.raises(ParameterError, match="sideways|bouncy|zip"):
            call()


def test_a_track_the_sequence_does_not_have_is_an_edit_error_everywhere(walk, tmp_path):
    _, sequence = walk
    for call in (lambda: sequence.track("nope"), lambda: sequence.sample([0.0], ["nope"]),
                 lambda: edit.set_value(sequence, 0.5, 1.0, "nope"),
                 lambda: plot_tracks({"walk": sequence}, ["nope"], tmp_path / "p.png")):
        with pytest.raises(EditError, match="no track named 'nope'"):
            call()


def test_a_name_the_hierarchy_does_not_have_is_a_hierarchy_error_everywhere(walk):
    figure, _ = walk
    for call in (lambda: figure.index("nope"), lambda: figure.dof_index(["nope"]), lambda: figure.group("nope")):
        with pytest.raises(HierarchyError, match="nope"):
            call()


def test_metadata_that_is_not_plain_data_is_an_edit_error_everywhere(walk):
    figure, sequence = walk
    live = {"live": object()}
    for call in (lambda: Sequence(sequence.times, {}, meta=live), lambda: Motion(figure, sequence, meta=live),
                 lambda: Hierarchy(figure.nodes, figure.groups, meta=live),
                 lambda: Group("hips", [0], 0, live), lambda: Node("eye", NodeType.CAMERA, camera=live)):
        with pytest.raises(EditError, match=r"\['live'\]: a object is not plain data"):
            call()


def test_a_bad_duration_is_a_parameter_error_everywhere():
    for duration in (-1.0, float("nan"), "1 s"):
        for call in (lambda: record(Still(), duration), lambda: frame_times(0.0, duration, 10.0),
                     lambda: frame_count(duration, 10.0)):
            with pytest.raises(ParameterError, match="duration"):
                call()


def test_a_bad_tension_or_slope_mode_is_a_parameter_error_wherever_keys_are_built():
    for call in (lambda: Track([0, 1], [0, 1], tension="taut"), lambda: Track([0, 1], [0, 1], tension=2.0),
                 lambda: Channel([0, 1], [0, 1], [0, 0], [0, 0], tension=float("nan"))):
        with pytest.raises(ParameterError, match="tension"):
            call()
    for call in (lambda: Track([0, 1], [0, 1], modes=9), lambda: Track([0, 1], [0, 1], modes=[0, 9]),
                 lambda: Sequence(np.arange(2.0), {"a": Channel([0, 1], [0, 1], [0, 0], [0, 77])})):
        with pytest.raises(ParameterError, match="slope mode"):
            call()


def test_keys_that_are_not_numbers_are_an_edit_error_and_times_or_poses_a_parameter_error(walk):
    figure, sequence = walk
    for call in (lambda: Track([0, "one"], [0, 1]), lambda: Track([0, 1], ["a", "b"]),
                 lambda: Track([0, 1], [0, 1], slopes=[0, 1, 2]),
                 lambda: Sequence.from_frames([0, 1], ["a"], [[1, 2, 3]]),
                 lambda: Sequence.from_frames([0, 1], ["a"], [["x"], ["y"]]),
                 lambda: Sequence.from_frames([0, 1], ["a", "a"], np.zeros((2, 2)))):
        with pytest.raises(EditError, match="numbers|times but|need 2 x 1|named twice"):
            call()
    for call in (lambda: Track([0, 1], [0, 1])("noon"), lambda: sequence.sample("noon"),
                 lambda: dof_values(figure, sequence, [["noon"]]), lambda: forward(figure, np.zeros(3)),
                 lambda: positions(figure, "pose")):
        with pytest.raises(ParameterError, match="times to evaluate|DOF values"):
            call()


def test_an_ill_formed_skeleton_is_a_hierarchy_error_however_it_is_built():
    node = Node("a")
    for call in (lambda: Node("a", type=42), lambda: Node("a", offset="xyz"), lambda: Node("", NodeType.NEUTRAL),
                 lambda: Node("a", mesh=[1]), lambda: Group("g", [0], "first"), lambda: Hierarchy(["a"]),
                 lambda: Hierarchy([node], [Group("g", [5], 5)]), lambda: Hierarchy([node], [("g", [0], 0)]),
                 lambda: Hierarchy([node], [Group("g", [0], 0), Group("g", [0], 0)]),
                 lambda: Hierarchy.from_dict({"nodes": [{"name": "c", "type": "CAMERA", "camera": [1]}]})):
        with pytest.raises(HierarchyError):
            call()


def test_a_bad_height_is_a_parameter_error_and_a_bad_figure_file_a_format_error(tmp_path):
    for height in (-1.0, 0, float("inf"), "tall", True):
        with pytest.raises(ParameterError, match="height"):
            humanoid(height)
    figure = tmp_path / "tiny.toml"
    figure.write_text('height = -2\n[[joint]]\nname = "hips"\n')
    with pytest.raises(FormatError, match="tiny.toml: ill-formed figure: height -2"):
        load_figure(figure)


junk = st.one_of(st.none(), st.booleans(), st.floats(), st.text(max_size=3),
                 st.dictionaries(st.text(max_size=2), st.integers()),
                 st.lists(st.one_of(st.floats(), st.text(max_size=2), st.none()), max_size=4))


@given(junk, junk, junk, junk, junk)
@settings(max_examples=200, deadline=None)
def test_any_input_to_the_model_is_accepted_or_refused_as_a_trackcore_error(walk, times, values, slopes, modes,
                                                                            tension):
    """What a script may hand the model never escapes as a bare TypeError or ValueError (the CLI's one line)."""
    figure, _ = walk
    calls = (lambda: Track(times, values, slopes, modes, 0.0 if tension is None else tension),
             lambda: Sequence.from_frames(times, ["a"], values, slopes),
             lambda: Track([0.0, 1.0], [0.0, 2.0])(times),
             lambda: Node("n", NodeType.JOINT, offset=values, axis=slopes, kind=modes, limits=tension),
             lambda: forward(figure, values))
    for call in calls:
        try:
            call()
        except TrackError:
            pass
