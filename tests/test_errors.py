"""One error class per kind of failure: the same check raises the same class wherever it is made."""

import numpy as np
import pytest

from trackcore import edit
from trackcore.bus import wire
from trackcore.compose import blend, concat
from trackcore.compress import compress
from trackcore.correct import coach_trainee
from trackcore.constraints import floor
from trackcore.errors import (DeviceError, EditError, FormatError, HierarchyError, ParameterError, ProtocolError, TrackError,
                              WireError)
from trackcore.figure import humanoid
from trackcore.input import InputEvent
from trackcore.plot import plot_tracks
from trackcore.sequence import Sequence, frame_times, record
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
