"""CURVE on a real broker: authorized keys are admitted, and a refused node says so at once instead of hearing nothing."""

import os
import stat
import time
from dataclasses import replace

import pytest

from bus_helpers import Processes, free_endpoint, json_line, wait_until
from trackcore.bus import BusError, Publisher, Subscriber, config, security


@pytest.fixture(scope="module")
def curve_bus(tmp_path_factory):
    """A CURVE broker admitting `viewer` (one for the module); keys for `server`, `viewer`, `stranger`."""
    keys = tmp_path_factory.mktemp("curve")
    for name in ("server", "viewer", "stranger"):
        security.make_keypair(keys, name)
    authorized = keys / "authorized"
    authorized.mkdir()
    (authorized / "viewer.key").write_bytes((keys / "viewer.key").read_bytes())
    pub, sub = free_endpoint(), free_endpoint()
    running = Processes({**os.environ, "PYTHONUNBUFFERED": "1", "TRACK_BUS_PUB": pub, "TRACK_BUS_SUB": sub})
    bus = running.start("bus", "--json", "--secret", keys / "server.key_secret", "--authorized", authorized)
    try:
        assert json_line(bus)["curve"] is True
        yield keys, running.env
    finally:
        running.cleanup()


def settings(curve_bus, client, server="server"):
    keys, env = curve_bus
    return replace(config.load(env["TRACK_BUS_PUB"], env["TRACK_BUS_SUB"]), keys=config.Keys(
        server_public=str(keys / f"{server}.key"),
        client_secret=str(keys / f"{client}.key_secret") if client else ""))


def refusal(make, use):
    """The BusError ``use(node)`` raises, and how long the node ran (from its connecting) before saying so."""
    with make() as node, pytest.raises(BusError) as error:
        started = time.monotonic()
        while time.monotonic() < started + 10:
            use(node)
    return str(error.value), time.monotonic() - started


@pytest.mark.parametrize("client, server, said", [
    ("stranger", "server", "refused this node's CURVE key"),
    (None, "server", "requires CURVE: set TRACK_BUS_SERVER_PUBLIC"),
    ("viewer", "stranger", "is TRACK_BUS_SERVER_PUBLIC the broker's own public key?"),
])
def test_a_node_the_broker_refuses_says_why_within_2_s(curve_bus, client, server, said):
    loaded = settings(curve_bus, client, server)
    message, took = refusal(lambda: Subscriber(["heartbeat/"], loaded), lambda s: s.recv(0.1))
    assert said in message and took < 2
    message, took = refusal(lambda: Publisher("refused", loaded), lambda p: (p.beat(), time.sleep(0.01)))
    assert said in message and took < 2


def test_an_authorized_node_hears_the_broker(curve_bus):
    with Subscriber(["heartbeat/"], settings(curve_bus, "viewer")) as subscriber:
        assert subscriber.recv(5)["node"] == "bus"


def test_a_refused_recorder_stops_with_one_error_line_and_exit_2(curve_bus, tmp_path):
    keys, env = curve_bus
    running = Processes({**env, "TRACK_BUS_SERVER_PUBLIC": str(keys / "server.key"),
                         "TRACK_BUS_CLIENT_SECRET": str(keys / "stranger.key_secret")})
    try:
        recorder = running.start("record", "--out", tmp_path / "takes", "--json")
        assert json_line(recorder)["event"] == "ready"
        assert recorder.wait(10) == 2
        assert wait_until(lambda: recorder.errors, 2)
        (line,) = "".join(recorder.errors).splitlines()
        assert line.startswith("track: error: the broker at ") and "refused this node's CURVE key" in line
    finally:
        running.cleanup()


def test_keys_are_new_files_and_the_secret_is_private_from_its_creation(tmp_path, processes, monkeypatch):
    opened = []
    real_open = os.open
    monkeypatch.setattr(os, "open", lambda path, flags, mode=0o777: (opened.append((str(path), flags, mode)),
                                                                    real_open(path, flags, mode))[1])
    old = os.umask(0)
    try:
        public, secret = security.make_keypair(tmp_path / "keys", "server")
    finally:
        os.umask(old)
    flags, mode = next((f, m) for p, f, m in opened if p == str(secret))
    assert flags & os.O_EXCL and flags & os.O_CREAT and mode == 0o600
    assert stat.S_IMODE(secret.stat().st_mode) == 0o600
    assert security._load(str(secret), need_secret=True)[0] == security._load(str(public), need_secret=False)[0]

    target = tmp_path / "elsewhere"
    (tmp_path / "planted").mkdir()
    (tmp_path / "planted" / "client.key_secret").symlink_to(target)
    keys = processes.start("keys", tmp_path / "planted")
    assert keys.wait(20) == 2 and not target.exists()
    assert wait_until(lambda: keys.errors, 2)
    (line,) = "".join(keys.errors).splitlines()
    assert line.startswith("track: error: ") and "client.key_secret exists already" in line
    assert not (tmp_path / "planted" / "client.key").exists()
