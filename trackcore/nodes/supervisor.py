"""The supervisor: starts the nodes of a setup file as processes, restarts crashed ones with backoff.

A setup file (TOML) lists nodes in start order::

    [bus]                          # optional: endpoints (and CURVE key files) every node uses
    pub = "tcp://127.0.0.1:7410"
    sub = "tcp://127.0.0.1:7411"
    # server_public = "keys/server.key", client_secret = "keys/studio.key_secret", ...

    [supervisor]                   # optional
    backoff = 0.5                  # first restart delay, doubled at each crash ...
    max_backoff = 30.0             # ... up to this; reset once a node has run for `stable` seconds
    stable = 10.0
    stop_timeout = 5.0             # SIGTERM, then SIGKILL after this long

    [[node]]
    name = "walker"
    verb = "run"                   # any `track` verb: bus, devices, run, play, record, deform, view
    args = ["walking", "--param", "rv=1.2"]
    restart = "on-failure"         # or "always", "never"

Each node runs as ``python -m trackcore.cli VERB ARGS`` in its own session (a Ctrl-C
reaches the supervisor alone, which then stops the nodes in reverse order).
"""

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field

from trackcore.errors import ParameterError
from trackcore.params import read_values

POLICIES = ("on-failure", "always", "never")
_BUS_KEYS = ("pub", "sub", "server_secret", "authorized", "server_public", "client_secret")
_SETTINGS = {"backoff": 0.5, "max_backoff": 30.0, "stable": 10.0, "stop_timeout": 5.0}


@dataclass
class NodeSpec:
    name: str
    verb: str
    args: list
    restart: str = "on-failure"


@dataclass
class Setup:
    nodes: list
    env: dict
    settings: dict


@dataclass
class Child:
    """One node's process and its history."""

    spec: NodeSpec
    process: subprocess.Popen | None = None
    started: float = 0.0
    restarts: int = 0
    delay: float = 0.0
    due: float | None = 0.0
    last_exit: int | None = None
    beats: dict = field(default_factory=dict)

    @property
    def state(self):
        if self.process is not None and self.process.poll() is None:
            return "running"
        return "waiting" if self.due is not None else "stopped"


def load(path, verbs):
    """Read and check a setup file; ``verbs`` are the `track` verbs that exist."""
    data = read_values(path)
    unknown = set(data) - {"bus", "supervisor", "node"}
    if unknown:
        raise ParameterError(f"{path}: unknown section(s) {', '.join(sorted(unknown))}")
    settings = dict(_SETTINGS)
    for key, value in data.get("supervisor", {}).items():
        if key not in settings or not isinstance(value, (int, float)) or value <= 0:
            raise ParameterError(f"{path}: [supervisor] {key} = {value!r}: known keys are "
                                 f"{', '.join(_SETTINGS)}, each a positive number")
        settings[key] = float(value)
    env = {}
    for key, value in data.get("bus", {}).items():
        if key not in _BUS_KEYS or not isinstance(value, str):
            raise ParameterError(f"{path}: [bus] takes {', '.join(_BUS_KEYS)} (strings), not {key} = {value!r}")
        env[f"TRACK_BUS_{key.upper()}"] = value
    nodes = []
    for i, item in enumerate(data.get("node", [])):
        where = f"{path}: node {i + 1}"
        if set(item) - {"name", "verb", "args", "restart"} or "verb" not in item:
            raise ParameterError(f"{where}: expected verb and optional name, args, restart")
        spec = NodeSpec(str(item.get("name", item["verb"])), item["verb"], list(item.get("args", [])),
                        item.get("restart", "on-failure"))
        if spec.verb not in verbs or spec.verb == "up":
            raise ParameterError(f"{where}: unknown verb {spec.verb!r} (known: {', '.join(sorted(verbs - {'up'}))})")
        if spec.restart not in POLICIES or not all(isinstance(a, str) for a in spec.args):
            raise ParameterError(f"{where}: restart must be one of {', '.join(POLICIES)}; args strings")
        if spec.name in {n.name for n in nodes}:
            raise ParameterError(f"{where}: duplicate name {spec.name!r}")
        nodes.append(spec)
    if not nodes:
        raise ParameterError(f"{path}: no [[node]] to start")
    return Setup(nodes, env, settings)


class Supervisor:
    """Keeps the setup's nodes running; ``on_event(**fields)`` hears of every start and exit."""

    def __init__(self, setup, on_event=lambda **fields: None):
        self.setup = setup
        self.children = [Child(spec) for spec in setup.nodes]
        self.on_event = on_event
        self._stopping = False

    def stop(self):
        self._stopping = True

    def run(self, heartbeats=None, on_status=None, every=5.0):
        """Supervise until stopped, then stop every node.

        ``heartbeats`` is an optional Subscriber of ``heartbeat/``; ``on_status(status())``
        is called every ``every`` seconds.
        """
        next_status = time.monotonic() + every
        try:
            while not self._stopping:
                now = time.monotonic()
                self.step(now)
                if on_status and now >= next_status:
                    next_status = now + every
                    on_status(self.status())
                message = heartbeats.recv(0.1) if heartbeats else time.sleep(0.1)
                if message is not None and message.kind == "heartbeat":
                    self._beat(message)
        finally:
            self.shutdown()

    def step(self, now):
        """Start what is due, notice what exited and schedule its restart."""
        settings = self.setup.settings
        for child in self.children:
            if child.process is not None and child.process.poll() is not None:
                code = child.process.returncode
                ran = now - child.started
                child.process, child.last_exit = None, code
                again = child.spec.restart == "always" or (child.spec.restart == "on-failure" and code != 0)
                child.delay = settings["backoff"] if ran >= settings["stable"] or not child.delay \
                    else min(child.delay * 2, settings["max_backoff"])
                child.due = now + child.delay if again else None
                self.on_event(event="exited", node=child.spec.name, code=code,
                              restart_in=round(child.delay, 3) if again else None)
            if child.process is None and child.due is not None and now >= child.due:
                self._start(child, now)

    def _start(self, child, now):
        spec = child.spec
        child.process = subprocess.Popen([sys.executable, "-m", "trackcore.cli", spec.verb, *spec.args],
                                         env={**os.environ, **self.setup.env}, stdin=subprocess.DEVNULL,
                                         start_new_session=True)
        if child.started:
            child.restarts += 1
        child.started, child.due = now, None
        self.on_event(event="started", node=spec.name, pid=child.process.pid, restarts=child.restarts)

    def _beat(self, message):
        for child in self.children:
            if child.process is not None and child.process.pid == message["pid"]:
                child.beats = {"state": message["state"], "at": time.monotonic(), **message.get("stats", {})}

    def status(self):
        """One dict per node: name, state, pid, restarts, last exit code, seconds since its heartbeat."""
        now = time.monotonic()
        return [{"node": c.spec.name, "state": c.state, "pid": c.process.pid if c.state == "running" else None,
                 "restarts": c.restarts, "last_exit": c.last_exit,
                 "heartbeat_age": round(now - c.beats["at"], 1) if c.beats else None,
                 "reported": c.beats.get("state")} for c in self.children]

    def shutdown(self):
        """SIGTERM every node in reverse start order, SIGKILL those still running after stop_timeout."""
        for child in self.children:
            child.due = None
        running = [c for c in reversed(self.children) if c.process is not None and c.process.poll() is None]
        for child in running:
            child.process.send_signal(signal.SIGTERM)
            try:
                child.process.wait(self.setup.settings["stop_timeout"])
            except subprocess.TimeoutExpired:
                child.process.kill()
                child.process.wait()
            self.on_event(event="stopped", node=child.spec.name, code=child.process.returncode)
