"""The device daemon: asks every registered device plugin what is connected, opens each device as it
appears, runs it through its pipeline and hands every event to the sinks (the bus publisher, a
printer, the spacenavd server).

Hotplug is by polling: every ``scan_interval`` seconds each plugin's ``probe(config)`` says what is
there (trackcore.device), so a device that appears is opened within a scan plus its handshake; one
that vanishes is closed, reported, and opened again when it comes back. Nothing a device does (a
read error, garbage, a plugin bug) stops the daemon.
"""

import logging
import select
import signal
import threading
import time

from .config import ConfigError
from .pipeline import Pipeline
from .spnav_server import SpnavServer
from .workers import Mailbox, Worker
from trackcore import plugins
from trackcore.device import DeviceSpec
from trackcore.errors import DeviceError
from trackcore.input import InputEvent

log = logging.getLogger("devices")

MAX_RETRY = 8.0
UNIT_SCALE = (1.0,) * 6


def probed(cls, config):
    """What the device plugin ``cls`` finds, by key; TypeError when it answers something else than specs."""
    specs = list(cls.probe(config))
    strays = [spec for spec in specs if not isinstance(spec, DeviceSpec)]
    if strays:
        raise TypeError(f"probe returned {strays[0]!r}, not a trackcore.device.DeviceSpec")
    return {spec.key: spec for spec in specs}


class Daemon:
    """Runs the devices the device plugins find; ``sinks`` are callables taking each processed
    :class:`InputEvent` (a sink with a ``tick()`` method also gets it called once per turn of the loop).

    ``classes`` are the device plugins by name (default: every one registered); ``reread`` returns
    the configuration again when SIGHUP asks for a reload (None: there is nothing to reread).
    """

    def __init__(self, config, *, sinks=(), classes=None, reread=None):
        self.config = config
        self.classes = dict(plugins.devices() if classes is None else classes)
        self.reread = reread
        self.sinks = list(sinks)
        self.mailbox = Mailbox()
        self.workers = {}
        self.devices = {}
        self.pipelines = {}
        self.retry = {}
        self.probe_errors = {}
        self.repeat_due = {}
        self.next_scan = 0.0
        self.stopping = threading.Event()
        self.reload_requested = False
        socket_path = config.daemon.spnav_socket
        self.spnav = None
        if socket_path:
            try:
                self.spnav = SpnavServer(socket_path, self.identities)
            except OSError as error:
                self.mailbox.close()
                raise DeviceError(f"cannot serve spacenavd clients on {socket_path}: {error.strerror}") from None

    def identities(self):
        """The identities of the open devices, in the order they were opened."""
        return [device.identity for device in self.devices.values()]

    # -- the loop ---------------------------------------------------------------------------

    def run(self):
        """Serve until ``stop()`` (or SIGTERM/SIGINT); SIGHUP reloads the configuration."""
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGHUP, lambda *_: self.request_reload())
            signal.signal(signal.SIGTERM, lambda *_: self.stop())
        try:
            while not self.stopping.is_set():
                self.step(0.5)
        finally:
            self.close()

    def stop(self):
        self.stopping.set()
        self.mailbox.wake()

    def request_reload(self):
        self.reload_requested = True
        self.mailbox.wake()

    def step(self, timeout):
        """One turn: scan if due, wait for input at most ``timeout`` s, dispatch what arrived."""
        now = time.monotonic()
        if now >= self.next_scan:
            self.scan()
            self.next_scan = now + self.config.daemon.scan_interval
        deadline = min([now + timeout, self.next_scan, *self.repeat_due.values()])
        sockets = self.spnav.sockets() if self.spnav else []
        polled = [device for device in self.devices.values() if hasattr(device, "fileno")]
        readable, _, _ = select.select([self.mailbox.read_fd, *polled, *sockets], [], [], max(0.0, deadline - now))
        for ready in readable:
            if ready in polled:
                self._read(ready)
            elif ready is not self.mailbox.read_fd:
                self.spnav.readable(ready)
        for message in self.mailbox.drain():
            self._handle(*message)
        self._repeat(time.monotonic())
        for sink in self.sinks:
            tick = getattr(sink, "tick", None)
            if tick:
                tick()
        if self.reload_requested:
            self.reload_requested = False
            self.reload()

    # -- devices coming and going -----------------------------------------------------------

    def scan(self):
        """Ask every plugin what is connected: open what is new (respecting retry backoff), close what left."""
        now = time.monotonic()
        for kind, cls in self.classes.items():
            specs = self._probe(kind, cls)
            if specs is None:
                continue
            for key in [k for k in self.devices if k[0] == kind and k not in specs]:
                self._lost(key, "no longer connected")
            for key, spec in specs.items():
                if key in self.workers or self.retry.get(key, (0.0, 0))[0] > now:
                    continue
                worker = Worker(key, lambda cls=cls, spec=spec: cls.open(spec, self.config.daemon), self.mailbox)
                self.workers[key] = worker
                worker.start()

    def _probe(self, kind, cls):
        """The plugin's specs by key, or None when its probe failed (said once, until it works again)."""
        try:
            specs = probed(cls, self.config.daemon)
        except Exception as error:  # a plugin's probe failing must not stop the daemon
            message = f"{type(error).__name__}: {error}"
            if self.probe_errors.get(kind) != message:
                log.warning("%s: probe failed: %s", kind, message)
            self.probe_errors[kind] = message
            return None
        self.probe_errors.pop(kind, None)
        return specs

    def _handle(self, what, key, *rest):
        if what == "attach" and key not in self.workers:
            self.workers[key] = Worker(key, rest[0], self.mailbox)
            self.workers[key].start()
        elif what == "opened":
            self._opened(key, rest[0])
        elif what == "events" and self.devices.get(key) is rest[0]:
            for event in rest[1]:
                self._dispatch(rest[0], event)
        elif what == "failed":
            self.workers.pop(key, None)
            self._back_off(key, rest[0])
        elif what == "gone" and self.devices.get(key) is rest[0]:
            self._lost(key, str(rest[1]))

    def _read(self, device):
        """Read a device the loop polls itself; a failure closes it, never the daemon."""
        key = next(k for k, d in self.devices.items() if d is device)
        try:
            events = device.read(0.0)
        except DeviceError as error:
            self._lost(key, str(error))
            return
        except Exception as error:  # a plugin's bug must not stop the daemon
            self._lost(key, f"{type(error).__name__}: {error}")
            return
        for event in events:
            self._dispatch(device, event)

    def _opened(self, key, device):
        self.devices[key] = device
        self.retry.pop(key, None)
        identity = device.identity
        settings = self.config.settings_for(identity.device_id, device.name)
        self.pipelines[identity.device_id] = Pipeline(settings, getattr(device, "full_scale", UNIT_SCALE))
        log.info("opened %s: %s on %s", identity.device_id, identity.name, identity.path)
        self._emit(self._notice("added", device, ""), identity)

    def _lost(self, key, reason):
        device = self.devices.pop(key)
        worker = self.workers.pop(key, None)
        if worker:
            worker.stop()
        if hasattr(device, "fileno"):
            device.close()
        device_id = device.identity.device_id
        self.pipelines.pop(device_id, None)
        self.repeat_due.pop(device_id, None)
        log.warning("closed %s: %s", device_id, reason)
        self._emit(self._notice("removed", device, reason), device.identity)

    def _back_off(self, key, error):
        failures = self.retry.get(key, (0.0, 0))[1] + 1
        delay = min(MAX_RETRY, self.config.daemon.scan_interval * 2 ** (failures - 1))
        self.retry[key] = (time.monotonic() + delay, failures)
        if failures == 1:
            log.warning("%s (retrying)", error)

    @staticmethod
    def _notice(kind, device, reason):
        identity = device.identity
        info = {"name": identity.name, "path": identity.path, "buttons": identity.buttons,
                "devtype": identity.devtype, "usbid": list(identity.usbid), "reason": reason}
        return InputEvent(device=identity.device_id, kind=kind, stamp=time.time_ns(), info=info)

    # -- events -----------------------------------------------------------------------------

    def _dispatch(self, device, event):
        device_id = device.identity.device_id
        pipeline = self.pipelines[device_id]
        try:
            processed = pipeline.process(event)
        except Exception as error:  # a malformed event from a plugin is dropped, never fatal
            log.warning("%s: event dropped: %s: %s", device_id, type(error).__name__, error)
            return
        if processed is None:
            return
        interval = pipeline.settings.repeat_interval_ms
        if processed.kind == "motion" and interval:
            self.repeat_due[device_id] = time.monotonic() + interval / 1000.0
        self._emit(processed, device.identity)

    def _repeat(self, now):
        for device_id, due in list(self.repeat_due.items()):
            if due > now:
                continue
            pipeline = self.pipelines[device_id]
            interval = pipeline.settings.repeat_interval_ms
            event = pipeline.repeated() if interval else None
            if event is None:
                del self.repeat_due[device_id]
                continue
            self.repeat_due[device_id] = now + interval / 1000.0
            identity = next(d.identity for d in self.devices.values() if d.identity.device_id == device_id)
            self._emit(event, identity)

    def _emit(self, event, identity):
        for sink in self.sinks:
            try:
                sink(event)
            except Exception as error:  # a failing sink is reported, never fatal
                log.warning("event sink %r failed: %s", sink, error)
        if self.spnav:
            try:
                self.spnav.publish(event, identity)
            except Exception as error:  # a client's trouble never stops the daemon
                log.warning("spacenavd socket: %s: %s", type(error).__name__, error)

    # -- configuration ----------------------------------------------------------------------

    def reload(self):
        """Read the configuration again; an invalid file keeps the current configuration."""
        if self.reread is None:
            return
        try:
            config = self.reread()
        except ConfigError as error:
            log.error("configuration not reloaded, keeping the previous one: %s", error)
            return
        self.config = config
        for device in self.devices.values():
            settings = config.settings_for(device.identity.device_id, device.name)
            self.pipelines[device.identity.device_id].reconfigure(settings)
        log.info("configuration reloaded from %s", config.path or "the package's defaults")

    def close(self):
        """Stop every worker (each closes its device) and the spacenavd server."""
        for worker in self.workers.values():
            worker.stop()
        for worker in self.workers.values():
            worker.join(timeout=2.0)
        if not any(worker.is_alive() for worker in self.workers.values()):
            self.mailbox.close()
        self.workers.clear()
        for device in self.devices.values():
            if hasattr(device, "fileno"):
                device.close()
        self.devices.clear()
        if self.spnav:
            self.spnav.close()
            self.spnav = None
