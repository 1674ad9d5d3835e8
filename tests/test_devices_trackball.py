"""Trackball emulation: drags become rotation or translation in the Spaceball frame."""

import math

import pytest

from trackcore_devices.trackball import (
    BTN_LEFT, BTN_RIGHT, EV_KEY, EV_REL, EV_SYN, KEY_LEFTSHIFT, REL_WHEEL, REL_X, REL_Y,
    Trackball, drag_rotation, sphere_point,
)
from trackcore.device import DeviceSpec
from trackcore.errors import DeviceError

POINTER = DeviceSpec("trackball", "pointer")


def test_virtual_trackball_surface_is_continuous_at_the_seam():
    r = 1 / math.sqrt(2)
    inside, outside = sphere_point(r - 1e-9, 0), sphere_point(r + 1e-9, 0)
    assert inside[2] == pytest.approx(outside[2], abs=1e-6)
    assert sphere_point(0, 0) == (0, 0, 1)


def test_horizontal_drag_turns_about_y_by_the_arc_angle():
    rotation = drag_rotation((0.0, 0.0), (0.1, 0.0))
    assert rotation[0] == 0 and rotation[2] == 0
    assert rotation[1] == pytest.approx(math.asin(0.1))


def test_drags_rotate_shift_or_second_button_translates_and_release_stops():
    ball = Trackball(Trackball.open(POINTER, None).identity, gain=2.0)
    assert ball.move(0.0, 0.0, 1) is None
    turn = ball.move(0.1, 0.0, 1)
    assert turn.motion[4] == pytest.approx(2 * math.asin(0.1)) and turn.motion[:3] == (0, 0, 0)
    up = ball.move(0.1, 0.2, 1, shift=True)
    assert up.motion[:3] == pytest.approx((0, 0.4, 0)) and up.motion[3:] == (0, 0, 0)
    assert ball.move(0.3, 0.2, 0b10) is None  # a new button: its drag starts here
    right = ball.move(0.5, 0.2, 0b10)
    assert right.motion[0] == pytest.approx(0.4)
    stop = ball.move(0.5, 0.2, 0)
    assert stop.motion == (0,) * 6
    assert ball.move(0.9, 0.9, 0) is None  # hovering is not motion
    wheel = ball.move(0.9, 0.9, 0, wheel=1.0)
    assert wheel.motion[2] == pytest.approx(-2.0)  # toward the viewer is -z in the Spaceball frame


def test_pointer_events_from_another_thread_are_read_as_events():
    ball = Trackball.open(POINTER, None)
    ball.pointer(0.0, 0.0, 1)
    ball.pointer(0.0, 0.1, 1)
    (event,) = ball.read(0.1)
    assert event.device == "trackball" and event.motion[3] == pytest.approx(-math.asin(0.1))
    assert ball.read(0.01) == []


def test_linux_input_events_drive_the_same_drags():
    ball = Trackball(Trackball.open(POINTER, None).identity, pixels_per_unit=100.0)
    assert ball.apply_input(EV_KEY, BTN_LEFT, 1) is None
    assert ball.apply_input(EV_SYN, 0, 0) is None  # the drag starts, nothing moved yet
    ball.apply_input(EV_REL, REL_X, 10)
    turn = ball.apply_input(EV_SYN, 0, 0)
    assert turn.motion[4] == pytest.approx(math.asin(0.1))
    ball.apply_input(EV_KEY, KEY_LEFTSHIFT, 1)
    ball.apply_input(EV_REL, REL_Y, -20)
    lift = ball.apply_input(EV_SYN, 0, 0)
    assert lift.motion[1] == pytest.approx(0.2)
    ball.apply_input(EV_KEY, BTN_LEFT, 0)
    ball.apply_input(EV_KEY, BTN_RIGHT, 1)
    ball.apply_input(EV_SYN, 0, 0)
    ball.apply_input(EV_REL, REL_X, 30)
    ball.apply_input(EV_REL, REL_WHEEL, 1)
    slide = ball.apply_input(EV_SYN, 0, 0)
    assert slide.motion[0] == pytest.approx(0.3) and slide.motion[2] == pytest.approx(-0.1)


def test_bad_spec_is_a_clear_error():
    with pytest.raises(DeviceError, match="expected 'pointer'"):
        Trackball.open(DeviceSpec("trackball", "mouse"), None)


def test_only_configured_pointer_devices_that_exist_are_probed(tmp_path):
    from trackcore_devices.config import parse

    present = tmp_path / "event5"
    present.touch()
    config = parse({"daemon": {"trackball": [f"evdev:{present}", f"evdev:{tmp_path / 'event6'}"]}}).daemon
    assert Trackball.probe(config) == [DeviceSpec("trackball", f"evdev:{present}")]
    assert Trackball.probe(None) == []
