"""The real libspnav (Debian libspnav0) through ctypes, and the real spacenavd in a private folder.

Under CI (CI=true) a missing library or daemon fails the test; elsewhere it is skipped.
"""

import ctypes
import ctypes.util
import os
import shutil
import subprocess
import time

import pytest

IN_CI = os.environ.get("CI", "").lower() == "true"
EVENT_MOTION, EVENT_BUTTON, EVENT_DEV = 1, 2, 3


def require(what, found):
    if found:
        return found
    message = f"{what} is not installed (apt-get install spacenavd libspnav0)"
    if IN_CI:
        pytest.fail(message)
    pytest.skip(message)


def libspnav():
    name = ctypes.util.find_library("spnav") or "libspnav.so.0"
    try:
        lib = ctypes.CDLL(name)
    except OSError:
        lib = None
    lib = require("libspnav", lib)
    lib.spnav_dev_name.argtypes = [ctypes.c_char_p, ctypes.c_int]
    lib.spnav_sensitivity.argtypes = [ctypes.c_double]
    return lib


class SpnavClient:
    """One libspnav connection (the library keeps one per process): open, poll, close."""

    def __init__(self, lib, socket_path, monkeypatch):
        self.lib = lib
        monkeypatch.setenv("SPNAV_SOCKET", str(socket_path))
        if lib.spnav_open() != 0:
            raise AssertionError(f"spnav_open failed on {socket_path}")

    def events(self, quiet=0.8, timeout=8.0):
        """Every event until none arrived for ``quiet`` seconds: ("motion", 6 ints) / ("press"|"release", n) / ("dev", op, type)."""
        out = []
        buffer = (ctypes.c_int * 16)()
        last = time.monotonic()
        deadline = last + timeout
        while time.monotonic() - last < quiet and time.monotonic() < deadline:
            kind = self.lib.spnav_poll_event(buffer)
            if kind == 0:
                time.sleep(0.005)
                continue
            last = time.monotonic()
            if kind == EVENT_MOTION:
                out.append(("motion", tuple(buffer[1:7])))
            elif kind == EVENT_BUTTON:
                out.append(("press" if buffer[1] else "release", buffer[2]))
            elif kind == EVENT_DEV:
                out.append(("dev", buffer[1], buffer[3]))
        return out

    def device_name(self):
        name = ctypes.create_string_buffer(128)
        length = self.lib.spnav_dev_name(name, 128)
        return length, name.value.decode()

    def close(self):
        self.lib.spnav_close()


class Spacenavd:
    """spacenavd 1.1 run in ``folder`` with a config naming one serial port; its socket is run/spnav.sock."""

    def __init__(self, folder, serial_port, extra=""):
        binary = require("spacenavd", shutil.which("spacenavd"))
        self.folder = folder
        (folder / "run").mkdir(exist_ok=True)
        config = folder / "spnavrc"
        config.write_text(f"serial = {serial_port}\ndead-zone = 0\n{extra}")
        self.log = folder / "spacenavd.log"
        self.process = subprocess.Popen(
            [binary, "-d", "-v", "-c", str(config), "-l", str(self.log)], cwd=folder,
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        self.socket = folder / "run" / "spnav.sock"

    def wait_socket(self, timeout=5.0):
        deadline = time.monotonic() + timeout
        while not self.socket.exists():
            if time.monotonic() > deadline or self.process.poll() is not None:
                raise AssertionError(f"spacenavd made no socket; log: {self.log_text()}")
            time.sleep(0.02)

    def log_text(self):
        return self.log.read_text() if self.log.exists() else ""

    def stop(self):
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(3)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(3)
