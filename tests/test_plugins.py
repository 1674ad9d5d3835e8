"""Plugins: what `track plugins` lists, a broken plugin, `track sample`, and a third-party package in a venv."""

import importlib.util
import json
import os
import shutil
import subprocess
from importlib.metadata import EntryPoint
from pathlib import Path

import numpy as np
import pytest

from bus_helpers import json_line, receive_until
from conftest import require
from trackcore import cli, formats, plugins
from trackcore.bus import Subscriber
from venv_helpers import fresh_venv, pip_install

THIRD_PARTY = Path(__file__).parent / "data" / "thirdparty_generator"
THIRD_PARTY_DEVICE = Path(__file__).parent / "data" / "thirdparty_device"


def run_json(capsys, *argv):
    assert cli.main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_track_plugins_lists_the_built_ins_with_modules_and_parameters(capsys):
    found = run_json(capsys, "plugins", "--json")
    generators = {g["name"]: g for g in found["generators"]}
    assert generators["walking"]["module"] == "trackcore_generators.walking"
    assert generators["keyframe"]["module"] == "trackcore_generators.keyframe"
    rv = {p["name"]: p for p in generators["walking"]["params"]}["rv"]
    assert (rv["type"], rv["range"], rv["unit"], rv["default"]) == ("float", "(0, 3]", "1/s", 1.0)
    for device in found["devices"]:
        assert device["module"].startswith("trackcore_devices.") and isinstance(device["params"], list)
    assert found["device_daemons"] == [{"name": "device_daemon", "module": "trackcore_devices.service", "in_use": True}]
    formats_by_name = {f["name"]: f for f in found["formats"]}
    assert ".bvh" in formats_by_name["bvh"]["extensions"] and formats_by_name["bvh"]["read"]
    assert all({"name", "module", "error"} <= set(f) for f in found["failed"])


def test_track_plugins_text_shows_each_generator_and_its_parameters(capsys):
    assert cli.main(["plugins"]) == 0
    text = capsys.readouterr().out
    assert "walking  (trackcore_generators.walking)" in text
    assert "rv = 1.0 (float, (0, 3], 1/s)" in text
    assert "formats:" in text and ".trk" in text
    assert "device_daemon  (trackcore_devices.service)  runs `track devices`" in text


def test_a_later_daemon_plugin_is_the_one_in_use_and_both_are_listed(capsys):
    class OtherDaemon:
        @plugins.hookimpl
        def trackcore_device_daemon(self):
            return lambda options: 0

    plugins.manager().register(OtherDaemon(), name="other_daemon")
    try:
        daemons = run_json(capsys, "plugins", "--json")["device_daemons"]
    finally:
        plugins.manager().unregister(name="other_daemon")
    assert [(d["name"], d["in_use"]) for d in daemons] == [("other_daemon", True), ("device_daemon", False)]
    assert daemons[0]["module"] == __name__
    assert [d.in_use for d in plugins.device_daemons()] == [True]


@pytest.fixture
def broken_entry_point(monkeypatch):
    real = plugins.entry_points

    def with_a_broken_one(group):
        return list(real(group=group)) + [EntryPoint("broken_one", "no_such_module_for_trackcore", group)]

    monkeypatch.setattr(plugins, "entry_points", with_a_broken_one)
    plugins.reload()
    yield
    monkeypatch.setattr(plugins, "entry_points", real)
    plugins.reload()


def test_a_plugin_that_fails_to_import_is_listed_and_the_host_keeps_working(broken_entry_point, capsys):
    failed = {f.name: f for f in plugins.failures()}
    assert "ModuleNotFoundError" in failed["broken_one"].error
    assert "walking" in plugins.generators()
    assert cli.main(["plugins"]) == 0
    text = capsys.readouterr().out
    assert "failed to load:" in text and "broken_one" in text and "no_such_module_for_trackcore" in text


def test_track_sample_records_a_generator_into_a_file(tmp_path, capsys):
    keys = tmp_path / "keys.toml"
    keys.write_text('[keys]\n"r_elbow.flexion" = [[0, 0], [1, 90], [2, 30]]\n')
    out = tmp_path / "elbow.trk"
    summary = run_json(capsys, "sample", "keyframe", str(out), "--duration", "2", "--rate", "50",
                       "--param", f"keys={keys}", "--json")
    assert summary["frames"] == 101
    motion = formats.read(out)
    sampled = motion.sequence.sample([0.0, 1.0, 2.0], ["r_elbow.flexion"])[:, 0]
    assert np.degrees(sampled) == pytest.approx([0, 90, 30], abs=1e-6)


@pytest.mark.parametrize("argv, words", [
    (["sample", "no_such_generator", "x.trk"], ["no generator named", "walking"]),
    (["sample", "walking", "x.trk", "--param", "rv=9"], ["rv", "(0, 3]"]),
    (["sample", "walking", "x.trk", "--param", "spede=1"], ["unknown parameter", "speed"]),
    (["sample", "walking", "x.xyz", "--duration", "0.1"], ["unknown file type"]),
])
def test_track_sample_user_errors_are_one_line(tmp_path, capsys, argv, words):
    argv = [a if not a.startswith("x.") else str(tmp_path / a) for a in argv]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("track: error:")
    for word in words:
        assert word in err[0]


@pytest.mark.parametrize("verb", ["plugins", "sample", "walk", "demo"])
def test_every_verb_has_help_with_an_example(verb, capsys):
    with pytest.raises(SystemExit) as leaving:
        cli.main([verb, "--help"])
    assert leaving.value.code == 0
    assert "example: track " + verb in capsys.readouterr().out


def _install_into_a_venv(root, package):
    """A fresh venv seeing this environment's packages (trackcore among them), with ``package`` installed."""
    require(importlib.util.find_spec("wheel") is not None, "the wheel package (test extra) lets pip build the package")
    python = fresh_venv(root / "venv")
    pip_install(python, shutil.copytree(package, root / "src"))
    return python


def test_a_third_party_generator_installed_in_a_venv_is_listed_sampled_and_run(tmp_path):
    python = _install_into_a_venv(tmp_path, THIRD_PARTY)

    bus = {"TRACK_BUS_PUB": f"ipc://{tmp_path}/pub", "TRACK_BUS_SUB": f"ipc://{tmp_path}/sub"}

    def track(*argv):
        return subprocess.run([str(python), "-m", "trackcore.cli", *argv], capture_output=True, text=True,
                              timeout=120, cwd=tmp_path, env={**os.environ, **bus})

    seen = subprocess.run([str(python), "-c", "import trackcore; print(trackcore.__file__)"], cwd=tmp_path,
                          capture_output=True, text=True, check=True).stdout.strip()
    assert seen == cli.__file__.replace("cli.py", "__init__.py")  # this environment's trackcore, not the base's

    listed = track("plugins", "--json")
    assert listed.returncode == 0, listed.stderr
    found = json.loads(listed.stdout)
    sway = {g["name"]: g for g in found["generators"]}["sway"]
    assert sway["module"] == "trackcore_sway"
    assert {p["name"] for p in sway["params"]} == {"amplitude", "frequency"}
    assert {f["name"]: f for f in found["failed"]}["sway_broken"]["error"].startswith("ImportError")
    assert "walking" in {g["name"] for g in found["generators"]}

    recorded = track("sample", "sway", "sway.trk", "--duration", "2", "--param", "amplitude=0.1",
                     "--param", "frequency=1")
    assert recorded.returncode == 0, recorded.stderr
    motion = formats.read(tmp_path / "sway.trk")
    times = np.linspace(0, 2, 201)
    sway_x = motion.sequence.sample(times, ["pelvis.tx"])[:, 0]
    assert sway_x == pytest.approx(0.1 * np.sin(2 * np.pi * times), abs=1e-6)

    live = track("run", "sway", "--duration", "0.5", "--param", "amplitude=0.2", "--record", "live.trk")
    assert live.returncode == 0, live.stderr
    played = formats.read(tmp_path / "live.trk").sequence
    assert played.frame_times().size >= 40
    assert abs(played.sample(played.frame_times(), ["pelvis.tx"])).max() == pytest.approx(0.2, abs=0.02)

    refused = track("sample", "sway", "sway.trk", "--param", "amplitude=2")
    assert refused.returncode == 2 and "amplitude" in refused.stderr and "Traceback" not in refused.stderr
    assert "sway" not in plugins.generators()  # this interpreter never saw the package


def test_a_third_party_device_installed_in_a_venv_is_opened_by_track_devices(tmp_path, broker, bus_config,
                                                                              processes):
    python = _install_into_a_venv(tmp_path, THIRD_PARTY_DEVICE)
    settings = tmp_path / "devices.toml"
    settings.write_text("[daemon]\nhid = false\n[devices.metronome]\ndead_zone = 0\nsensitivity = 2.0\n")
    track = [str(python), "-m", "trackcore.cli"]

    listed = subprocess.run([*track, "devices", "--list", "--json", "--config", settings], cwd=tmp_path,
                            capture_output=True, text=True, timeout=60)
    assert listed.returncode == 0, listed.stderr
    assert {"device": "metronome-0", "kind": "metronome", "path": "metronome:0", "name": "Metronome",
            "connected": True} in [json.loads(line) for line in listed.stdout.splitlines()]

    with Subscriber(["input/"], bus_config) as subscriber:
        daemon = processes.start("devices", "--config", settings, "--json", track=track, cwd=tmp_path)
        added = json_line(daemon, timeout=20)
        assert (added["device"], added["kind"], added["info"]["name"]) == ("metronome-0", "added", "Metronome")
        messages = []
        assert receive_until(subscriber, messages, lambda m: m["kind"] == "motion" and m["raw"][0] >= 10, 20), (
            daemon.errors)
        assert processes.stop(daemon) == 0
    assert {m.topic for m in messages} == {"input/metronome-0"} and {m["src"] for m in messages} == {"devices"}
    motions = [m for m in messages if m["kind"] == "motion"]
    ticks = [m["raw"][0] for m in motions]
    assert ticks == list(range(ticks[0], ticks[0] + len(ticks)))  # every tick, in order
    assert all(m["motion"][0] == 2.0 * m["raw"][0] for m in motions)  # its [devices.metronome] settings apply
    assert motions[-1]["axes"][0] == pytest.approx(2.0 * ticks[-1] / 1000)  # its full scale normalizes
    assert {tuple(m["pressed"]) for m in messages if m["kind"] == "button"} == {(0,), ()}
    assert "metronome" not in plugins.devices()  # this interpreter never saw the package
