"""`track devices` as a real process: printed events, SIGHUP reloads, one-line errors, the bus."""

import json
import queue
import signal
import subprocess
import sys
import time

from bus_helpers import ROOT, receive_until, wait_until
from devices_helpers import emulators
from trackcore.bus import Subscriber

D1 = bytes.fromhex("44 00 10 00 64 FF 9C 01 00 00 00 00 00 00 01 0D")
CONFIG = "[daemon]\nhid = false\nstartup_delay = 0.05\nscan_interval = 0.2\n[defaults]\ndead_zone = 0\nsensitivity = {}\n"


def track(*args, timeout=20):
    return subprocess.run([sys.executable, "-m", "trackcore.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


def next_json(process, kind, timeout=8.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            line = process.lines.get(timeout=max(0.01, deadline - time.monotonic()))
        except queue.Empty:
            break
        event = json.loads(line)
        if event["kind"] == kind:
            return event
    raise AssertionError(f"no {kind} event; stderr: {''.join(process.errors)}")


def test_help_shows_an_example():
    result = track("devices", "--help")
    assert result.returncode == 0 and "example: track devices --config" in result.stdout


def test_bad_input_is_one_line_without_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[defaults]\ndead_zone = [1, 2]\n")
    for args, words in ((["--serial", "/dev/ttyS0:mouse"], "unknown protocol 'mouse'"),
                        (["--config", str(bad)], "bad.toml:2: defaults.dead_zone must be one number or a list of 6"),
                        (["--spnav-socket", str(tmp_path / "no" / "such" / "dir.sock"), "--no-bus", "--no-hid"],
                         "cannot serve spacenavd clients")):
        result = track("devices", *args)
        assert result.returncode == 2, result.stderr
        assert result.stderr.strip().splitlines()[-1].startswith("track: error: ") and words in result.stderr
        assert "Traceback" not in result.stderr


def test_printed_events_and_sighup_reload(tmp_path, processes):
    config = tmp_path / "devices.toml"
    config.write_text(CONFIG.format(1.0))
    device = emulators.spaceball()
    try:
        daemon = processes.start("devices", "--config", config, "--serial", device.port, "--json", "--no-bus")
        added = next_json(daemon, "added")
        assert added["info"]["name"] == "Spaceball 3003/3003C"
        device.write(D1)
        assert next_json(daemon, "motion")["motion"] == [100, -100, 256, 0, 0, 1]
        config.write_text(CONFIG.format(2.0))
        daemon.send_signal(signal.SIGHUP)
        assert wait_until(lambda: "configuration reloaded from" in "".join(daemon.errors), 5)
        device.write(D1)
        assert next_json(daemon, "motion")["motion"] == [200, -200, 512, 0, 0, 2]
        config.write_text("[defaults]\nsensitivity = 'loud'\n")
        daemon.send_signal(signal.SIGHUP)
        assert wait_until(lambda: "configuration not reloaded" in "".join(daemon.errors), 5)
        device.write(D1)
        assert next_json(daemon, "motion")["motion"] == [200, -200, 512, 0, 0, 2]
        assert processes.stop(daemon) == 0
        errors = "".join(daemon.errors)
        assert "configuration not reloaded, keeping the previous one" in errors and "devices.toml:2" in errors
        assert "Traceback" not in errors
    finally:
        device.close()


def test_input_messages_reach_a_subscriber_through_a_real_broker(tmp_path, broker, bus_config, processes):
    config = tmp_path / "devices.toml"
    config.write_text(CONFIG.format(1.0))
    device = emulators.spaceball()
    name = "spaceball-" + device.port.rsplit("/", 1)[1]
    try:
        with Subscriber(["input/"], bus_config) as subscriber:
            daemon = processes.start("devices", "--config", config, "--serial", device.port)
            messages = []
            added = lambda m: m.topic == f"input/{name}" and m["kind"] == "added"  # noqa: E731
            assert receive_until(subscriber, messages, added, 8), daemon.errors
            device.write(D1 + bytes.fromhex("4B 01 01 0D"))
            assert receive_until(subscriber, messages, lambda m: m["kind"] == "button", 5), daemon.errors
            motion = next(m for m in messages if m["kind"] == "motion")
            button = next(m for m in messages if m["kind"] == "button")
            assert motion.topic == f"input/{name}" and motion["device"] == name
            assert motion["raw"] == [100, -100, 256, 0, 0, 1] and motion["src"] == "devices"
            assert motion["axes"] == [100 / 8000, -100 / 8000, 256 / 8000, 0, 0, 1 / 1600]
            assert button["pressed"] == [0, 4] and button["buttons"] == 0b10001
            assert processes.stop(daemon) == 0
    finally:
        device.close()


def test_list_shows_configured_ports_and_whether_they_are_present(tmp_path):
    result = track("devices", "--list", "--json", "--no-hid", "--serial", f"{tmp_path}/ttyNONE:magellan",
                   "--config", str(ROOT / "configs" / "devices.toml"))
    assert result.returncode == 0, result.stderr
    entries = [json.loads(line) for line in result.stdout.splitlines()]
    assert {"device": None, "kind": "magellan", "path": f"{tmp_path}/ttyNONE", "name": "", "connected": False} in entries


def test_pointer_events_from_a_viewer_drive_the_trackball(tmp_path, broker, bus_config, processes):
    from trackcore.bus import Publisher

    config = tmp_path / "devices.toml"
    config.write_text(CONFIG.format(1.0))
    with Subscriber(["input/"], bus_config) as subscriber, Publisher("viewer", bus_config) as viewer:
        daemon = processes.start("devices", "--config", config)
        assert viewer.wait_for_subscriber("control/devices", 8), daemon.errors
        viewer.send("control/devices", {"set": {"pointer": {"x": 0.0, "y": 0.0, "buttons": 1}}})
        viewer.send("control/devices", {"set": {"pointer": {"x": 0.5, "y": 0.0, "buttons": 9, "shift": "no"}}})
        messages = []
        added = lambda m: m.topic == "input/trackball-viewer" and m["kind"] == "added"  # noqa: E731
        assert receive_until(subscriber, messages, added, 5), daemon.errors
        viewer.send("control/devices", {"set": {"pointer": {"x": 0.1, "y": 0.0, "buttons": 1}}})
        assert receive_until(subscriber, messages, lambda m: m["kind"] == "motion", 5), daemon.errors
        motion = next(m for m in messages if m["kind"] == "motion")
        assert motion["device"] == "trackball-viewer"
        assert motion["motion"][4] > 0.09 and motion["motion"][:3] == [0, 0, 0]
        assert processes.stop(daemon) == 0
        assert "bad value" in "".join(daemon.errors)
