"""Latency of the device daemon: last byte of a Spaceball ``D`` packet written to a pty -> decoded event.

Measured in the same run, on the same pty, against a bare ``select`` + ``os.read`` loop that
only waits for the packet's CR (the floor: what the kernel and a Python thread cost), and,
with a real broker, to the ``input/*`` message at a subscriber in another process. The three
are measured in interleaved rounds so that load from other work hits them alike.
Bar (issue 8): p99 under 2 ms. Exit 1 if a bar is missed.
"""

import os
import select
import socket
import subprocess
import sys
import threading
import time
import tty
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from trackcore_devices.config import parse  # noqa: E402
from trackcore_devices.daemon import Daemon  # noqa: E402
from trackcore_devices.spaceball_protocol import escape  # noqa: E402

ROUNDS, PER_ROUND = 5, 400
BAR_MS = 2.0
HELLO = b"@1 Spaceball alive and well after a poweron reset.\r@2 Firmware version 2.63 created on 11-Jan-1994.\r"
SUBSCRIBER = """
import sys, time
from trackcore.bus import Subscriber, config
with Subscriber(["input/"], config.load(sys.argv[1], sys.argv[2])) as subscriber:
    print("ready", flush=True)
    while True:
        for message in subscriber.messages(0.5):
            if message["kind"] == "motion":
                print(time.perf_counter_ns(), flush=True)
"""


def packet(n):
    axes = [(n * 37 + i) % 4000 - 2000 for i in range(6)]
    return b"D" + escape(b"\x00\x10" + b"".join(a.to_bytes(2, "big", signed=True) for a in axes)) + b"\r"


def percentile(values, q):
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


class Arrivals:
    """Monotonic stamps of arrivals (a daemon sink, a reader thread, a subscriber's lines)."""

    def __init__(self):
        self.stamps = []
        self.got = threading.Event()

    def note(self, stamp=None):
        self.stamps.append(time.perf_counter_ns() if stamp is None else stamp)
        self.got.set()

    def __call__(self, event):
        if event.kind == "motion":
            self.note()


class Pty:
    def __init__(self):
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.port = os.ttyname(self.slave)

    def drain(self):
        while select.select([self.master], [], [], 0)[0]:
            os.read(self.master, 4096)

    def timed(self, arrivals, count):
        """Write ``count`` packets one at a time; latency from the write to each arrival (ns)."""
        latencies = []
        for n in range(count):
            arrivals.got.clear()
            start = time.perf_counter_ns()
            os.write(self.master, packet(n))
            if not arrivals.got.wait(1.0):
                raise SystemExit(f"packet {n}: nothing arrived within 1 s")
            latencies.append(arrivals.stamps[-1] - start)
            self.drain()
            time.sleep(0.0005)
        return latencies


def bare_round(pty):
    arrivals = Arrivals()
    done = threading.Event()

    def reader():
        while not done.is_set():
            if select.select([pty.slave], [], [], 0.05)[0] and b"\r" in os.read(pty.slave, 4096):
                arrivals.note()

    thread = threading.Thread(target=reader, daemon=True)
    thread.start()
    latencies = pty.timed(arrivals, PER_ROUND)
    done.set()
    thread.join(1.0)
    return latencies


def daemon_round(pty, sinks, arrivals, wait_subscriber=None):
    config = parse({"daemon": {"hid": False, "bus": False, "serial": [pty.port], "startup_delay": 0.0,
                               "spaceball_reply": 1.0}, "defaults": {"dead_zone": 0}})
    daemon = Daemon(config, sinks=sinks)
    os.write(pty.master, HELLO)
    thread = threading.Thread(target=daemon.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 5
    while not daemon.devices and time.monotonic() < deadline:
        time.sleep(0.01)
    if not daemon.devices:
        raise SystemExit("the daemon did not open the pty")
    if wait_subscriber:
        wait_subscriber(next(iter(daemon.devices.values())).device_id)
    time.sleep(0.05)
    pty.drain()
    try:
        return pty.timed(arrivals, PER_ROUND)
    finally:
        daemon.stop()
        thread.join(5)


class Bus:
    """A `track bus` broker and a subscriber process printing the arrival stamp of each input message."""

    def __init__(self):
        from trackcore.bus import config as bus_config
        from trackcore_devices.bus_sink import BusSink

        pub, sub = free_endpoint(), free_endpoint()
        self.broker = subprocess.Popen([sys.executable, "-m", "trackcore.cli", "bus", "--pub", pub, "--sub", sub,
                                        "--json"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, cwd=ROOT)
        self.broker.stdout.readline()
        self.listener = subprocess.Popen([sys.executable, "-c", SUBSCRIBER, pub, sub], stdout=subprocess.PIPE, cwd=ROOT)
        self.listener.stdout.readline()
        self.arrivals = Arrivals()
        threading.Thread(target=self._collect, daemon=True).start()
        self.sink = BusSink("bench-devices", bus_config.load(pub, sub))

    def _collect(self):
        for line in self.listener.stdout:
            self.arrivals.note(int(line))

    def wait_subscriber(self, device_id):
        self.sink.publisher.wait_for_subscriber(f"input/{device_id}", 5)

    def close(self):
        self.sink.close()
        for process in (self.listener, self.broker):
            process.terminate()
            process.wait(5)


def free_endpoint():
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return f"tcp://127.0.0.1:{probe.getsockname()[1]}"


def main():
    pty = Pty()
    try:
        bus = Bus()
    except ImportError:
        bus = None
    results = {"bare os.read loop": [], "daemon: pty -> InputEvent": []}
    if bus:
        results["daemon: pty -> input/* at a subscriber"] = []
    try:
        for _ in range(ROUNDS):
            results["bare os.read loop"] += bare_round(pty)
            arrivals = Arrivals()
            results["daemon: pty -> InputEvent"] += daemon_round(pty, [arrivals], arrivals)
            if bus:
                results["daemon: pty -> input/* at a subscriber"] += daemon_round(
                    pty, [bus.sink], bus.arrivals, bus.wait_subscriber)
    finally:
        if bus:
            bus.close()
        os.close(pty.master)
        os.close(pty.slave)
    count = ROUNDS * PER_ROUND
    print(f"{count} Spaceball D packets per path, one at a time, {ROUNDS} interleaved rounds; latency in ms")
    print(f"{'path':<42} {'p50':>7} {'p99':>7} {'max':>7}")
    for name, values in results.items():
        p50, p99, worst = (percentile(values, q) / 1e6 for q in (0.5, 0.99, 1.0))
        print(f"{name:<42} {p50:7.3f} {p99:7.3f} {worst:7.3f}")
    floor = percentile(results["bare os.read loop"], 0.99)
    failed = False
    for name, values in list(results.items())[1:]:
        p99 = percentile(values, 0.99)
        ok = p99 / 1e6 < BAR_MS
        failed |= not ok
        print(f"{name}: p99 {p99 / 1e6:.3f} ms (bar < {BAR_MS} ms) {'PASS' if ok else 'FAIL'}; "
              f"{p99 / floor:.1f}x the bare read loop's p99")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
