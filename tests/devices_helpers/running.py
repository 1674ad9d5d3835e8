"""Run a Daemon in a thread for a test and wait, bounded in time, for the events it emits."""

import contextlib
import threading

from trackcore import plugins
from trackcore_devices.config import parse
from trackcore_devices.daemon import Daemon

QUICK = {"startup_delay": 0.05, "spaceball_reply": 0.6, "magellan_reply": 0.25}
FAST = parse({"daemon": QUICK}).daemon
NO_DEAD_ZONE = {"dead_zone": 0}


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
        found = self.wait_count(predicate, 1, timeout)
        if not found:
            raise AssertionError(f"no {what} within {timeout} s; got {[(e.device, e.kind) for e in self.events]}")
        return found

    def wait_count(self, predicate, count, timeout=3.0):
        """The events matching ``predicate`` once ``count`` of them arrived (fewer after ``timeout``)."""
        with self.changed:
            self.changed.wait_for(lambda: len([e for e in self.events if predicate(e)]) >= count, timeout)
            return [e for e in self.events if predicate(e)]

    def of(self, kind, device=None):
        return [e for e in list(self.events) if e.kind == kind and (device is None or e.device == device)]


def config(hid=False, scan_interval=0.2, defaults=None, devices=None, **daemon):
    """Settings as a devices.toml would give them, with quick serial handshakes and no dead zone."""
    return parse({"daemon": {**QUICK, "hid": hid, "scan_interval": scan_interval, **daemon},
                  "defaults": NO_DEAD_ZONE if defaults is None else defaults, "devices": devices or {}})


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


def daemon(collector, *, serial=(), hid=None, cfg=None, spnav_socket=""):
    """A daemon on the registered plugins, its SpaceMouse bound to the fake ``hid`` when one is given."""
    cfg = cfg or config(hid=hid is not None)
    cfg = cfg.with_daemon(serial=(*cfg.daemon.serial, *serial), spnav_socket=spnav_socket)
    classes = plugins.devices() if hid is None else {**plugins.devices(), "spacemouse": hid.spacemouse()}
    return Daemon(cfg, sinks=[collector], classes=classes)

