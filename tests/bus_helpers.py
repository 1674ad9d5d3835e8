"""Support for the bus tests: free loopback ports, `track` processes that are always cleaned up, frames.

The fixtures built on these (bus_config, processes, broker) live in conftest.py."""

import json
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED_BVH = ROOT.parent / "shared" / "data" / "bvh"


def free_port():
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def free_endpoint():
    """A TCP endpoint on 127.0.0.1 whose port was free a moment ago."""
    return f"tcp://127.0.0.1:{free_port()}"


class Processes:
    """`track` subprocesses started by one test; every one is killed at the end of the test."""

    def __init__(self, env):
        self.env = env
        self.started = []

    def start(self, *args, env=None, track=None, cwd=ROOT):
        """Start ``track ARGS`` (``track``: the command, default this interpreter's trackcore.cli) in ``cwd``;
        its stdout lines go to ``process.lines``, stderr to ``process.errors``."""
        process = subprocess.Popen(
            [*(track or [sys.executable, "-m", "trackcore.cli"]), *map(str, args)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
            env={**self.env, **(env or {})}, cwd=cwd)
        process.lines, process.errors = queue.Queue(), []
        threading.Thread(target=_pump, args=(process.stdout, process.lines.put), daemon=True).start()
        threading.Thread(target=_pump, args=(process.stderr, process.errors.append), daemon=True).start()
        self.started.append(process)
        return process

    def stop(self, process, sig=signal.SIGTERM, timeout=10):
        """Send ``sig`` and wait; return the exit code (the test fails if it does not exit)."""
        process.send_signal(sig)
        return process.wait(timeout)

    def cleanup(self):
        for process in self.started:
            if process.poll() is None:
                process.kill()
            process.wait(5)


def _pump(stream, put):
    for line in stream:
        put(line.decode())
    stream.close()


def json_line(process, timeout=10):
    """The next JSON line the process prints on stdout, within ``timeout`` seconds."""
    try:
        return json.loads(process.lines.get(timeout=timeout))
    except queue.Empty:
        raise AssertionError(
            f"no output from {process.args} within {timeout}s; stderr: {''.join(process.errors)}"
        ) from None


def wait_until(predicate, timeout, step=0.02):
    """Poll ``predicate`` until it is true (returns True) or ``timeout`` seconds pass (False)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(step)
    return predicate()


def receive_until(subscriber, messages, predicate, timeout):
    """Append what ``subscriber`` receives to ``messages`` until one satisfies ``predicate``; True if one did."""
    def arrived():
        messages.extend(subscriber.messages(0.1))
        return any(predicate(m) for m in messages)

    return wait_until(arrived, timeout)


def synthetic_skeleton(figure, dofs):
    """Skeleton fields for a chain of ``dofs`` translational joints along x (a valid hierarchy)."""
    from trackcore.bus import messages
    from trackcore.hierarchy import TRANSLATIONAL, Hierarchy, Node, NodeType

    nodes = [Node("root")]
    for i in range(dofs):
        nodes.append(Node(f"j{i}.t", NodeType.JOINT, nodes[-1].name, (0.1, 0, 0), (1, 0, 0), TRANSLATIONAL))
    hierarchy = Hierarchy(nodes, name=figure)
    return messages.skeleton(figure, hierarchy, 100.0)


def publish_frames(figure, count, rate, dofs, node="synthetic"):
    """Publish a skeleton and ``count`` frames (value j of frame n = n + j/1000) at ``rate`` Hz."""
    import numpy as np

    from trackcore.bus import Publisher, messages

    skeleton = synthetic_skeleton(figure, dofs)
    with Publisher(node, linger=5) as publisher:
        publisher.send(f"skeleton/{figure}", skeleton, retain=True)
        publisher.wait_for_subscriber(f"frame/{figure}", 10)
        start = time.monotonic()
        offsets = np.arange(dofs) / 1000
        for n in range(count):
            delay = start + n / rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            publisher.beat()
            publisher.send(f"frame/{figure}",
                           messages.frame(figure, skeleton["layout"], n, n / rate, n + offsets))
        return {"sent": publisher.sent, "dropped": publisher.dropped}


if __name__ == "__main__":
    figure, count, rate, dofs = sys.argv[1], *map(int, sys.argv[2:5])
    print(json.dumps(publish_frames(figure, count, rate, dofs)), flush=True)
