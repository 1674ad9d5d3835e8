"""The device-independent event and its bus message."""

import pytest

from trackcore.errors import WireError
from trackcore.input import InputEvent, button_numbers


def test_message_round_trip():
    event = InputEvent(device="spaceball-ttyS0", kind="button", axes=(0.5, 0, 0, 0, 0, -1), raw=(1, 2, 3, 4, 5, 6),
                       buttons=0b101, pressed=(2,), released=(1,), stamp=123, motion=(4000, 0, 0, 0, 0, -1600))
    message = event.message()
    assert message["axes"] == [0.5, 0, 0, 0, 0, -1] and message["pressed"] == [2]
    assert InputEvent.from_message({**message, "v": 1, "src": "devices", "seq": 0}) == event


def test_bad_messages_are_wire_errors():
    with pytest.raises(WireError, match="unknown input event kind"):
        InputEvent.from_message({"device": "x", "kind": "explosion"})
    with pytest.raises(WireError, match="exactly 6 axes"):
        InputEvent.from_message({"device": "x", "kind": "motion", "axes": [1, 2]})


def test_button_numbers():
    assert button_numbers(0) == () and button_numbers(0b1010_0001) == (0, 5, 7)
