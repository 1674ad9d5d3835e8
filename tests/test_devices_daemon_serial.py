"""The daemon with serial devices played on pseudo-terminals, opened with pyserial like real ports."""

import os
import re
import termios
import time

import pytest

from bus_helpers import wait_until
from trackcore.device import DeviceSpec
from trackcore.errors import DeviceError
from trackcore_devices.magellan import Magellan
from trackcore_devices.magellan_protocol import encode_axes
from trackcore_devices.serial_probe import parse_serial_spec
from trackcore_devices.spaceball import Spaceball
from devices_helpers import emulators
from devices_helpers.running import FAST, Collector, daemon, running

EXAMPLE_1 = bytes.fromhex("44 00 10 00 64 FF 9C 01 00 00 00 00 00 00 01 0D")
EXAMPLE_2 = bytes.fromhex("44 02 00 00 5E 4D 5E 51 00 FF FF 00 5E 5E 00 5E 53 FE D4 0D")
AXES_1 = (100, -100, 256, 0, 0, 1)
AXES_2 = (13, 4352, -1, 94, 19, -300)


def open_port(port, protocol=None):
    """The built-in serial plugin for ``protocol`` opens ``port`` as the daemon would (None: probed)."""
    plugin = Magellan if protocol == "magellan" else Spaceball
    return plugin.open(DeviceSpec(plugin.name, port, details=protocol), FAST)


def opened(events, timeout=3.0):
    return events.wait_for(lambda e: e.kind == "added", timeout, "device opened")[0]


def test_spaceball_handshake_worked_examples_and_model():
    device = emulators.spaceball(firmware="2.42")
    events = Collector()
    try:
        with running(daemon(events, serial=[device.port + ":spaceball"])):
            added = opened(events)
            assert added.info["name"] == "Spaceball 1003/2003/2003C" and added.info["buttons"] == 8
            device.wait_received(b"\rCB\rMSSV\rk\r")
            assert bytes(device.received).startswith(b"\r@RESET\r")
            device.write(b"\x00\x00\x11\r\n" + EXAMPLE_1 + EXAMPLE_2 + bytes.fromhex("4B 01 01 0D 4B 00 5E 4D 0D"))
            motions = events.wait_count(lambda e: e.kind == "motion", 2)
            assert [m.raw for m in motions] == [AXES_1, AXES_2]
            assert motions[0].axes[0] == pytest.approx(100 / 8000) and motions[1].axes[5] == pytest.approx(-300 / 1600)
            presses = events.wait_count(lambda e: e.kind == "button", 2)
            assert [(b.pressed, b.released) for b in presses] == [((0, 4), ()), ((2, 3), (4,))]
            assert {e.device for e in events.events} == {added.device}
    finally:
        device.close()


def test_packets_split_at_every_byte_offset_through_the_pty():
    device = emulators.spaceball()
    events = Collector()
    stream = EXAMPLE_2 + EXAMPLE_1
    try:
        with running(daemon(events, serial=[device.port])):
            opened(events)
            for cut in range(1, len(EXAMPLE_2)):
                device.write(stream[:cut])
                time.sleep(0.003)
                device.write(stream[cut:])
            expected = 2 * (len(EXAMPLE_2) - 1)
            motions = events.wait_count(lambda e: e.kind == "motion", expected)
            assert [m.raw for m in motions] == [AXES_2, AXES_1] * (len(EXAMPLE_2) - 1)
    finally:
        device.close()


def test_an_at_1_mid_stream_re_initialises_the_spaceball():
    device = emulators.spaceball()
    events = Collector()
    try:
        with running(daemon(events, serial=[device.port])):
            opened(events)
            device.wait_received(b"\rCB\rMSSV\rk\r")
            device.write(b"@1 Spaceball alive and well after a poweron reset.\r@2 Firmware version 2.63 created\r")
            assert wait_until(lambda: bytes(device.received).count(b"\rCB\rMSSV\rk\r") == 2, 2.0)
            device.write(EXAMPLE_1)
            assert events.wait_for(lambda e: e.kind == "motion")[0].raw == AXES_1
    finally:
        device.close()


def test_a_spaceball_that_announced_itself_before_the_reset_is_detected():
    device = emulators.spaceball(answer_reset=False)
    try:
        device.write(emulators.SPACEBALL_HELLO.replace(b"{firmware}", b"2.63"))
        spaceball = open_port(device.port, "spaceball")
        assert spaceball.identity.name == "Spaceball 3003/3003C"
        spaceball.close()
    finally:
        device.close()


def test_keys_then_advanced_keys_switch_to_the_4000_and_ignore_keys():
    device = emulators.spaceball(firmware="2.42")
    events = Collector()
    try:
        with running(daemon(events, serial=[device.port])) as running_daemon:
            opened(events)
            device.write(b"K\x00\x01\r")
            events.wait_for(lambda e: e.kind == "button" and e.pressed == (0,))
            device.write(bytes.fromhex("2E 21 01 0D") + b"K\x00\x02\r" + bytes.fromhex("2E 00 80 0D"))
            buttons = events.wait_count(lambda e: e.kind == "button", 3)
            assert [b.buttons for b in buttons] == [1, 1 | 1 << 7, 1 << 6]
            (spaceball,) = running_daemon.devices.values()
            assert spaceball.identity.buttons == 12 and spaceball.identity.devtype == 0x102
            assert spaceball.right_handed is False
    finally:
        device.close()


def test_garbage_and_error_packets_never_stop_the_stream(caplog):
    device = emulators.spaceball()
    events = Collector()
    try:
        with running(daemon(events, serial=[device.port])):
            opened(events)
            device.write(b"D\x00\x01\r" + b"EDE\r" + b"\x7f\xff\xfe\r" + b"D^\r" + b"D" + b"x" * 300 + b"\r" + EXAMPLE_1)
            assert events.wait_for(lambda e: e.kind == "motion")[0].raw == AXES_1
        text = caplog.text
        assert "D packet with 2 bytes" in text and "transmit timeout" in text
        assert "unknown packet type 0x7f" in text and "longer than 128" in text
    finally:
        device.close()


def test_magellan_probe_start_up_and_frame():
    device = emulators.magellan()
    events = Collector()
    try:
        with running(daemon(events, serial=[device.port])):
            added = opened(events, timeout=4)
            assert added.info["name"] == "Magellan SpaceMouse" and added.info["buttons"] == 11
            device.wait_received(b"c3B\r")
            sent = bytes(device.received)
            assert sent.index(b"vQ\r") < sent.index(b"m3\r") < sent.index(b"c3B\r")
            device.write(b"dHBA5G?HKH000H0A6GNA6H06B\r\n" + b"kABA\r" + b"d" + encode_axes((1, 2, 3, 4, 5, 6)) + b"\r")
            motions = events.wait_count(lambda e: e.kind == "motion", 2)
            assert motions[0].raw == (533, -117, 0, 22, -490, 98)
            assert motions[0].motion == (533, -117, 0, 22, -490, -98)
            assert motions[1].motion == (1, 2, -3, 4, 5, -6)
            (keys,) = events.wait_for(lambda e: e.kind == "button")
            assert keys.pressed == (0, 5, 8)
    finally:
        device.close()


def test_serial_spec_parsing():
    assert parse_serial_spec("/dev/ttyS0:magellan") == ("/dev/ttyS0", "magellan")
    assert parse_serial_spec("/dev/ttyS0") == ("/dev/ttyS0", None)
    with pytest.raises(DeviceError, match="unknown protocol 'mouse'"):
        parse_serial_spec("/dev/ttyS0:mouse")


def test_silent_port_is_a_clear_error():
    device = emulators.PtyDevice()
    try:
        with pytest.raises(DeviceError, match="neither a Spaceball nor a Magellan"):
            open_port(device.port)
    finally:
        device.close()


def test_a_pty_that_disappears_and_comes_back(tmp_path):
    link = str(tmp_path / "ttySPACEBALL")
    device = emulators.spaceball(link=link)
    events = Collector()
    try:
        with running(daemon(events, serial=[link])):
            first = opened(events)
            assert first.device == "spaceball-ttySPACEBALL"
            device.unplug()
            removed = events.wait_for(lambda e: e.kind == "removed", 2.0, "device closed")[0]
            assert removed.device == first.device
            assert re.search(r"ttySPACEBALL: (port closed|read error)|no longer connected", removed.info["reason"])
            assert not os.path.exists(link)
            device.replug()
            replugged = time.monotonic()
            again = events.wait_count(lambda e: e.kind == "added", 2, timeout=2.0)
            assert len(again) == 2, "the replugged Spaceball was not opened again within 2 s"
            assert time.monotonic() - replugged < 2.0
            device.write(EXAMPLE_1)
            assert events.wait_for(lambda e: e.kind == "motion")[0].device == first.device
    finally:
        device.close()


def test_link_settings_reach_the_port():
    spaceball = emulators.spaceball()
    magellan = emulators.magellan()
    try:
        opened_spaceball = open_port(spaceball.port, "spaceball")
        iflag, _, cflag, _, ispeed, _, _ = termios.tcgetattr(spaceball.slave)
        assert iflag & termios.IXON and iflag & termios.IXOFF
        assert not cflag & termios.CSTOPB and not cflag & termios.CRTSCTS
        assert cflag & termios.CSIZE == termios.CS8 and ispeed == termios.B9600
        opened_magellan = open_port(magellan.port, "magellan")
        iflag, _, cflag, _, ispeed, _, _ = termios.tcgetattr(magellan.slave)
        assert cflag & termios.CSTOPB and cflag & termios.CRTSCTS and not iflag & termios.IXON
        assert ispeed == termios.B9600
        opened_spaceball.close()
        opened_magellan.close()
    finally:
        spaceball.close()
        magellan.close()


def test_a_magellan_found_by_probing_after_the_spaceball_probe_fails():
    device = emulators.magellan()
    try:
        found = open_port(device.port)
        assert found.name == "magellan" and bytes(device.received).startswith(b"\r@RESET\r")
        assert termios.tcgetattr(device.slave)[2] & termios.CSTOPB
        found.close()
    finally:
        device.close()
