"""Devices played on pseudo-terminals and a fake hidapi, speaking the protocols of the spec."""

import os
import select
import threading
import time
import tty

SPACEBALL_HELLO = (
    b"\x11\r"
    b"@1 Spaceball alive and well after a poweron reset.\r"
    b"@2 Firmware version {firmware} created on 11-Jan-1994.\r"
)
MAGELLAN_VERSION = b"v  MAGELLAN  Version 6.70 3Dconnexion GmbH 05/11/02\r"


class PtyDevice:
    """A pty whose master side is the device; ``port`` (the slave, or a stable symlink to it) is
    what the daemon opens. A responder thread answers host commands and records them."""

    def __init__(self, link=None, answers=None):
        self.link = link
        self.answers = dict(answers or {})
        self.received = bytearray()
        self._plug()

    def _plug(self):
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.slave_path = os.ttyname(self.slave)
        if self.link:
            if os.path.lexists(self.link):
                os.unlink(self.link)
            os.symlink(self.slave_path, self.link)
        self.port = self.link or self.slave_path
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._respond, daemon=True)
        self._thread.start()

    def _respond(self):
        pending = b""
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([self.master], [], [], 0.05)
                if not ready:
                    continue
                chunk = os.read(self.master, 1024)
            except OSError:
                return
            self.received += chunk
            pending += chunk
            for command, reply in self.answers.items():
                if command in pending:
                    pending = pending.replace(command, b"", 1)
                    if reply:
                        self.write(reply)

    def write(self, data):
        os.write(self.master, data)

    def wait_received(self, marker, timeout=5.0):
        deadline = time.monotonic() + timeout
        while marker not in self.received:
            if time.monotonic() > deadline:
                raise AssertionError(f"the host never sent {marker!r}; got {bytes(self.received)!r}")
            time.sleep(0.01)

    def unplug(self):
        """The device vanishes: both pty ends close (the daemon's next read fails) and the link goes."""
        self._stop.set()
        self._thread.join(1.0)
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass
        if self.link and os.path.lexists(self.link):
            os.unlink(self.link)

    def replug(self):
        self.received = bytearray()
        self._plug()

    close = unplug


def spaceball(link=None, firmware="2.63", answer_reset=True):
    """A Spaceball that answers ``@RESET`` with start-up junk and its ``@1``/``@2`` lines."""
    hello = SPACEBALL_HELLO.replace(b"{firmware}", firmware.encode())
    return PtyDevice(link, {b"@RESET\r": hello if answer_reset else b""})


def magellan(link=None, version=MAGELLAN_VERSION):
    """A Magellan that answers ``vQ`` with its version line."""
    return PtyDevice(link, {b"vQ\r": version})


class FakeHidHandle:
    """An open fake HID device: replays queued reports, fails like hidapi once unplugged."""

    def __init__(self, hub, path):
        self.hub = hub
        self.path = path
        self.written = []
        self.reports = []
        self.failure = None
        self.ready = threading.Condition()

    def read(self, size, timeout_ms=0):
        with self.ready:
            if not self.reports and self.path in self.hub.present:
                self.ready.wait(timeout_ms / 1000.0)
            if self.path not in self.hub.present:
                raise OSError("read error")
            if self.failure and self.reports:
                raise self.failure
            return self.reports.pop(0)[:size] if self.reports else []

    def write(self, data):
        self.written.append(list(data))
        return len(data)

    def close(self):
        self.hub.closed.append(self.path)


class FakeHid:
    """Stands in for the ``hid`` module: a device list that tests change, handles that replay reports."""

    def __init__(self):
        self.present = {}
        self.handles = {}
        self.closed = []

    def plug(self, path, vendor_id, product_id, product="", usage_page=1, usage=8):
        self.present[path] = {
            "path": path, "vendor_id": vendor_id, "product_id": product_id, "product_string": product,
            "usage_page": usage_page, "usage": usage, "serial_number": "", "interface_number": 0,
        }

    def unplug(self, path):
        self.present.pop(path, None)
        handle = self.handles.get(path)
        if handle:
            with handle.ready:
                handle.ready.notify_all()

    def enumerate(self):
        return list(self.present.values())

    def open(self, path):
        if path not in self.present:
            raise OSError("open failed")
        self.handles[path] = FakeHidHandle(self, path)
        return self.handles[path]

    def spacemouse(self):
        """The SpaceMouse plugin bound to this fake instead of hidapi."""
        from trackcore_devices.spacemouse import SpaceMouse

        return type("SpaceMouse", (SpaceMouse,), {"transport": self})

    def send(self, path, *reports):
        handle = self.handles[path]
        with handle.ready:
            handle.reports.extend(list(r) for r in reports)
            handle.ready.notify_all()
