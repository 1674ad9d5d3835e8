"""A serial port opened with pyserial and read without blocking: the link under serial devices."""

import os
import select
import time

import serial

from .base import DeviceError, DeviceGone


class _KeepInput(serial.Serial):
    """pyserial's port, except that opening it keeps what the device already sent
    (pyserial flushes input on open, as spacenavd does, and so misses an early ``@1``)."""

    def _reset_input_buffer(self):
        pass


class SerialLink:
    """One open serial port: ``read(timeout)`` returns what arrived, ``DeviceGone`` when it vanished.

    pyserial asserts DTR and RTS on open, as the devices want (spacenavd means to but
    calls TIOCMGET instead of TIOCMSET). Nothing is flushed on open, so a device that announced itself before the
    host spoke is still heard.
    """

    def __init__(self, path, *, stopbits=1, xonxoff=False, rtscts=False):
        self.path = path
        try:
            self.port = _KeepInput(
                path, baudrate=9600, bytesize=8, parity="N", stopbits=stopbits,
                xonxoff=xonxoff, rtscts=rtscts, timeout=0, write_timeout=1.0,
            )
        except (serial.SerialException, OSError, ValueError) as error:
            raise DeviceError(f"{path}: cannot open serial port: {error}") from None
        self._fd = self.port.fileno()

    def configure(self, *, stopbits, xonxoff, rtscts):
        """Change the line settings (the Magellan probe moves from 8N1 XON/XOFF to 8N2 RTS/CTS)."""
        try:
            self.port.stopbits = stopbits
            self.port.xonxoff = xonxoff
            self.port.rtscts = rtscts
        except (serial.SerialException, OSError, ValueError) as error:
            raise DeviceGone(f"{self.path}: cannot configure the port: {error}") from None

    def fileno(self):
        return self._fd

    def read(self, timeout=0.0):
        """Bytes that arrived within ``timeout`` seconds (b"" when none)."""
        try:
            ready, _, _ = select.select([self._fd], [], [], timeout)
            if not ready:
                return b""
            data = os.read(self._fd, 4096)
        except BlockingIOError:
            return b""
        except (OSError, ValueError) as error:
            raise DeviceGone(f"{self.path}: read error: {error}") from None
        if not data:
            raise DeviceGone(f"{self.path}: port closed")
        return data

    def read_for(self, seconds, until=None):
        """Read for up to ``seconds``; ``until(chunk)`` returning True stops early."""
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            chunk = self.read(min(left, 0.05))
            if chunk and until and until(chunk):
                return

    def write(self, data):
        try:
            self.port.write(data)
        except (serial.SerialException, OSError) as error:
            raise DeviceGone(f"{self.path}: write error: {error}") from None

    def close(self):
        try:
            self.port.close()
        except (serial.SerialException, OSError):
            pass
