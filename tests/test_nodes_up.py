"""`track up` as a process: starts a setup, restarts crashes with growing backoff, stops everything on Ctrl-C."""

import os
import signal
import time

import pytest

from bus_helpers import ROOT, SHARED_BVH, json_line, receive_until
from trackcore.bus import Subscriber
from trackcore.nodes import supervisor


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def events_until(process, predicate, timeout):
    seen = []
    deadline = time.monotonic() + timeout
    while not (seen and predicate(seen[-1])):
        seen.append(json_line(process, max(0.1, deadline - time.monotonic())))
    return seen


def test_up_supervises_restarts_with_backoff_and_stops_cleanly(tmp_path, processes, bus_config):
    setup = tmp_path / "setup.toml"
    setup.write_text(f"""
[bus]
pub = "{bus_config.pub}"
sub = "{bus_config.sub}"

[supervisor]
backoff = 0.2
max_backoff = 0.8
stop_timeout = 5

[[node]]
name = "bus"
verb = "bus"

[[node]]
name = "player"
verb = "play"
args = ["{SHARED_BVH / 'sinusoidal_4joint.bvh'}", "--figure", "sine", "--loop"]

[[node]]
name = "recorder"
verb = "record"
args = ["--out", "{tmp_path / 'takes'}", "--figure", "sine"]

[[node]]
name = "broken"
verb = "play"
args = ["{tmp_path / 'missing.bvh'}"]
""")
    heartbeats = Subscriber(["heartbeat/"], bus_config)
    up = processes.start("up", setup, "--json")
    events = events_until(up, lambda e: e["event"] == "exited" and e["node"] == "broken" and e["restart_in"] == 0.8, 60)
    started = {e["node"]: e["pid"] for e in events if e["event"] == "started"}
    assert set(started) == {"bus", "player", "recorder", "broken"}
    delays = [e["restart_in"] for e in events if e["event"] == "exited" and e["node"] == "broken"]
    assert delays[:3] == [0.2, 0.4, 0.8] and all(e["code"] == 2 for e in events if e["event"] == "exited")
    os.kill(started["player"], signal.SIGKILL)
    events = events_until(up, lambda e: e["event"] == "started" and e["node"] == "player", 20)
    exited = [e for e in events if e["event"] == "exited" and e["node"] == "player"]
    assert exited[0]["code"] == -signal.SIGKILL and events[-1]["pid"] != started["player"]
    beats = []
    with heartbeats:  # the new player is playing (its signal handlers are set) before everything stops
        assert receive_until(heartbeats, beats, lambda m: (m["pid"], m["state"]) == (events[-1]["pid"], "playing"), 30)
    assert processes.stop(up, signal.SIGINT, timeout=30) == 0
    rest = events_until(up, lambda e: e["event"] == "down", 10)
    stops = [e for e in rest if e["event"] == "stopped" and e["node"] != "broken"]
    assert [e["node"] for e in stops] == ["recorder", "player", "bus"]
    assert {e["node"]: e["code"] for e in stops} == {"recorder": 0, "player": 0, "bus": 0}
    assert all(not alive(pid) for pid in [*started.values(), events[-1]["pid"]])
    assert [n["state"] for n in rest[-1]["nodes"]] == ["stopped"] * 4
    reported = {n["node"]: n["reported"] for n in rest[-1]["nodes"]}
    assert reported["bus"] == "running" and reported["player"] == "playing" and reported["recorder"] == "recording"
    assert len(list((tmp_path / "takes").glob("sine-*.trk"))) >= 1


@pytest.mark.parametrize("text, message", [
    ('[[node]]\nverb = "fly"\n', "unknown verb 'fly'"),
    ('[[node]]\nverb = "bus"\nrestart = "sometimes"\n', "restart must be one of"),
    ('[supervisor]\nbackoff = -1\n[[node]]\nverb = "bus"\n', "backoff = -1"),
    ("", "no [[node]] to start"),
])
def test_bad_setups_are_refused_with_a_reason(tmp_path, text, message):
    path = tmp_path / "setup.toml"
    path.write_text(text)
    with pytest.raises(supervisor.ParameterError, match=message.replace("[", r"\[")):
        supervisor.load(path, {"bus", "play", "record"})


@pytest.mark.parametrize("name", ["studio.toml", "headless-recorder.toml"])
def test_the_shipped_setups_name_known_verbs_only_if_present(name):
    verbs = {"bus", "devices", "run", "play", "record", "deform", "view"}
    setup = supervisor.load(ROOT / "configs" / "setups" / name, verbs)
    assert setup.nodes[0].verb == "bus" and "record" in [n.verb for n in setup.nodes]
