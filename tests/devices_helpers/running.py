"""Run a Daemon in a thread for a test and wait, bounded in time, for the events it emits."""

import contextlib
import threading
import time

from trackcore_devices.config import Config, DaemonSettings
from trackcore_devices.daemon import Daemon
from trackcore_devices.serial_probe import SerialTiming

FAST = SerialTiming(startup_delay=0.05, spaceball_reply=0.6, magellan_reply=0.25)
NO_DEAD_ZONE = {"dead_zone": (0.0,) * 6}


class Collector:
    """A sink that keeps every event and lets a test wait for the ones it expects."""

    def __init__(self):
        self.events = []
        self.changed = threading.Condition()

    def __call__(self, event):
        with self.changed:
            self.events.append(event)
            self.changed.notify_all()

    def wait_for(self, predicate, timeout=3.0, what="events"):
        """The events matching ``predicate`` once at least one arrived; AssertionError on timeout."""
        deadline = time.monotonic() + timeout
        with self.changed:
            while True:
                found = [e for e in self.events if predicate(e)]
                if found:
                    return found
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError(f"no {what} within {timeout} s; got {[(e.device, e.kind) for e in self.events]}")
                self.changed.wait(left)

    def wait_count(self, predicate, count, timeout=3.0):
        deadline = time.monotonic() + timeout
        while True:
            found = [e for e in list(self.events) if predicate(e)]
            if len(found) >= count or time.monotonic() > deadline:
                return found
            time.sleep(0.01)

    def of(self, kind, device=None):
        return [e for e in list(self.events) if e.kind == kind and (device is None or e.device == device)]


def config(hid=False, scan_interval=0.2, defaults=None, **daemon):
    settings = DaemonSettings(hid=hid, scan_interval=scan_interval, **daemon)
    return Config(settings, dict(NO_DEAD_ZONE if defaults is None else defaults))


@contextlib.contextmanager
def running(daemon):
    """Run ``daemon`` in a thread; stop it and wait (bounded) for it on exit."""
    thread = threading.Thread(target=daemon.run, daemon=True)
    thread.start()
    try:
        yield daemon
    finally:
        daemon.stop()
        thread.join(5.0)
        assert not thread.is_alive(), "the daemon did not stop within 5 s"


def daemon(collector, *, serial=(), hid=None, cfg=None, **kwargs):
    return Daemon(cfg or config(hid=hid is not None), serial=serial, sinks=[collector],
                  hid_transport=hid, timing=kwargs.pop("timing", FAST), **kwargs)

