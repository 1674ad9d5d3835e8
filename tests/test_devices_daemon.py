"""The daemon with HID devices on a fake hidapi: hotplug, several devices, read errors, repeat, reload."""

import logging
import time

import pytest

from bus_helpers import wait_until
from trackcore_devices.config import builtin, load
from trackcore_devices.daemon import Daemon
from trackcore_devices.workers import Mailbox
from devices_helpers import emulators
from devices_helpers.running import Collector, config, daemon, running

NAV = b"/dev/hidraw0"
WIRELESS = b"/dev/hidraw1"
REPORT_1 = bytes.fromhex("01 76 00 00 00 FA FF")
REPORT_2 = bytes.fromhex("02 00 00 E2 FF 00 00")
SINGLE = bytes.fromhex("01 2C 01 00 00 A2 FE 00 00 00 00 5E 01")


def test_hid_device_appears_vanishes_and_comes_back_within_2_s():
    hub = emulators.FakeHid()
    events = Collector()
    with running(daemon(events, hid=hub)) as running_daemon:
        assert wait_until(lambda: running_daemon.next_scan > 0, 2.0)  # a first scan found nothing
        assert events.of("added") == []
        hub.plug(NAV, 0x046D, 0xC626, "SpaceNavigator")
        plugged = time.monotonic()
        (added,) = events.wait_for(lambda e: e.kind == "added", 2.0)
        assert time.monotonic() - plugged < 2.0
        assert added.device == "spacemouse-046d-c626" and added.info["usbid"] == [0x046D, 0xC626]
        hub.send(NAV, REPORT_1, REPORT_2)
        (motion,) = events.wait_for(lambda e: e.kind == "motion")
        assert motion.raw == (118, 0, -6, 0, -30, 0)
        assert motion.motion == (118, 6, 0, 0, 0, 30)
        assert motion.axes == pytest.approx((118 / 350, 6 / 350, 0, 0, 0, 30 / 350))
        hub.unplug(NAV)
        (removed,) = events.wait_for(lambda e: e.kind == "removed", 2.0)
        assert removed.device == added.device and "read error" in removed.info["reason"]
        assert hub.closed == [NAV]
        hub.plug(NAV, 0x046D, 0xC626, "SpaceNavigator")
        assert len(events.wait_count(lambda e: e.kind == "added", 2, timeout=2.0)) == 2


def test_several_devices_at_once_each_with_its_own_id():
    hub = emulators.FakeHid()
    hub.plug(NAV, 0x046D, 0xC626)
    hub.plug(WIRELESS, 0x256F, 0xC62E)
    serial = emulators.spaceball()
    events = Collector()
    try:
        with running(daemon(events, hid=hub, serial=[serial.port])):
            assert len(events.wait_count(lambda e: e.kind == "added", 3, timeout=3.0)) == 3
            hub.send(NAV, REPORT_1, REPORT_2)
            hub.send(WIRELESS, SINGLE)
            serial.write(bytes.fromhex("44 00 10 00 64 FF 9C 01 00 00 00 00 00 00 01 0D"))
            motions = events.wait_count(lambda e: e.kind == "motion", 3)
            by_device = {m.device: m.raw for m in motions}
            assert by_device == {
                "spacemouse-046d-c626": (118, 0, -6, 0, -30, 0),
                "spacemouse-256f-c62e": (300, 0, -350, 0, 0, 350),
                f"spaceball-{serial.port.rsplit('/', 1)[1]}": (100, -100, 256, 0, 0, 1),
            }
    finally:
        serial.close()


def test_a_read_error_or_a_plugin_bug_never_stops_the_daemon(caplog):
    hub = emulators.FakeHid()
    hub.plug(NAV, 0x046D, 0xC626)
    events = Collector()
    with running(daemon(events, hid=hub)):
        events.wait_for(lambda e: e.kind == "added")
        hub.handles[NAV].failure = ZeroDivisionError("plugin bug")
        hub.send(NAV, REPORT_1)
        events.wait_for(lambda e: e.kind == "removed")
        hub.plug(WIRELESS, 0x256F, 0xC62E)
        events.wait_for(lambda e: e.kind == "added" and e.device == "spacemouse-256f-c62e")
        hub.send(WIRELESS, SINGLE)
        assert events.wait_for(lambda e: e.kind == "motion")[0].raw == (300, 0, -350, 0, 0, 350)
    assert "ZeroDivisionError: plugin bug" in caplog.text


def test_repeat_interval_resends_a_held_puck_in_milliseconds():
    hub = emulators.FakeHid()
    hub.plug(WIRELESS, 0x256F, 0xC62E)
    events = Collector()
    cfg = config(hid=True, defaults={"dead_zone": 0, "repeat_interval_ms": 50})
    with running(daemon(events, hid=hub, cfg=cfg)) as running_daemon:
        (added,) = events.wait_for(lambda e: e.kind == "added")
        hub.send(WIRELESS, SINGLE)
        held = events.wait_count(lambda e: e.kind == "motion", 5)
        assert len(held) >= 5 and {m.motion for m in held} == {held[0].motion}
        gaps = [(b.stamp - a.stamp) / 1e9 for a, b in zip(held, held[1:])]
        assert min(gaps) >= 0.045, gaps  # one every 50 ms (spacenavd would repeat every 50 µs)
        hub.send(WIRELESS, bytes([1]) + bytes(12))
        (rest,) = events.wait_for(lambda e: e.kind == "motion" and not any(e.motion))
        assert wait_until(lambda: added.device not in running_daemon.repeat_due, 2.0)
        assert events.of("motion")[-1] is rest  # at rest: the repeats stopped


def test_sighup_reload_applies_a_valid_file_and_keeps_the_previous_one_on_error(tmp_path, caplog):
    path = tmp_path / "devices.toml"
    path.write_text("[daemon]\nhid = true\nscan_interval = 0.2\n[defaults]\ndead_zone = 0\nsensitivity = 1.0\n")
    hub = emulators.FakeHid()
    hub.plug(WIRELESS, 0x256F, 0xC62E)
    events = Collector()
    running_daemon = Daemon(load(path), sinks=[events], classes={"spacemouse": hub.spacemouse()},
                            reread=lambda: load(path))
    with running(running_daemon):
        (added,) = events.wait_for(lambda e: e.kind == "added")
        sensitivity = lambda: running_daemon.pipelines[added.device].settings.sensitivity  # noqa: E731
        path.write_text("[daemon]\nhid = true\n[defaults]\ndead_zone = 0\nsensitivity = 2.0\n")
        running_daemon.request_reload()
        assert wait_until(lambda: sensitivity() == 2.0, 2.0)
        hub.send(WIRELESS, SINGLE)
        assert events.wait_count(lambda e: e.kind == "motion", 1)[0].motion[0] == 600.0
        path.write_text("[defaults]\nsensitivity = \"loud\"\n")
        with caplog.at_level(logging.ERROR):
            running_daemon.request_reload()
            assert wait_until(lambda: "keeping the previous one" in caplog.text, 2.0)
        hub.send(WIRELESS, bytes.fromhex("01 0A 00 00 00 00 00 00 00 00 00 00 00"))
        assert events.wait_count(lambda e: e.kind == "motion", 2)[1].motion[0] == 20.0
    assert "keeping the previous one" in caplog.text and "devices.toml:2" in caplog.text


def test_config_per_device_id_applies_to_that_device_only():
    hub = emulators.FakeHid()
    hub.plug(NAV, 0x046D, 0xC626)
    hub.plug(WIRELESS, 0x256F, 0xC62E)
    cfg = config(hid=True, devices={"spacemouse-256f-c62e": {"invert": ["tx"]}})
    events = Collector()
    with running(daemon(events, hid=hub, cfg=cfg)):
        events.wait_count(lambda e: e.kind == "added", 2)
        hub.send(NAV, bytes.fromhex("01 0A 00 00 00 00 00"), bytes([2]) + bytes(6))
        hub.send(WIRELESS, bytes.fromhex("01 0A 00 00 00 00 00 00 00 00 00 00 00"))
        motions = {m.device: m.motion[0] for m in events.wait_count(lambda e: e.kind == "motion", 2)}
        assert motions == {"spacemouse-046d-c626": 10.0, "spacemouse-256f-c62e": -10.0}
    assert builtin().settings_for("spacemouse-256f-c62e", "spacemouse").invert == (False,) * 6


def test_a_wake_after_the_mailbox_closed_writes_nothing_anywhere(tmp_path):
    """stop() may wake the daemon after its loop closed the mailbox (a test's running() does): the
    pipe's descriptor numbers may name other files by then, which must not get its byte."""
    mailbox = Mailbox()
    mailbox.close()
    others = [open(tmp_path / name, "wb") for name in ("a", "b")]  # take the freed descriptor numbers
    try:
        mailbox.wake()
        mailbox.close()
    finally:
        for other in others:
            other.close()
    assert [(tmp_path / name).read_bytes() for name in ("a", "b")] == [b"", b""]
