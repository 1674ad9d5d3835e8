"""One thread per device opening: handshakes may take seconds and must not delay other devices.

A device with a file descriptor (serial ports, input devices) is then handed to the
daemon, whose select reads it with no thread in between; one without (hidapi) is read
by its worker until it fails. Workers never touch the daemon's state: they put messages
on a queue and wake the daemon's select through a pipe.
"""

import logging
import os
import threading

from trackcore.device import Identity
from trackcore.errors import DeviceError

log = logging.getLogger(__name__)

READ_SLICE = 0.2


class Mailbox:
    """A queue of worker messages plus a pipe whose read end wakes the daemon's select."""

    def __init__(self):
        import queue

        self.queue = queue.SimpleQueue()
        self.read_fd, self.write_fd = os.pipe()
        os.set_blocking(self.read_fd, False)
        os.set_blocking(self.write_fd, False)
        self._open = threading.Lock()  # held while the pipe is being closed, and for good after
        self._closed = False

    def put(self, *message):
        self.queue.put(message)
        self.wake(wait=True)  # never skipped for another thread's wake, which may have written before the put

    def wake(self, wait=False):
        """Wake the select; nothing once the mailbox is closed or closing (its descriptor numbers
        may already name another file). Never waits unless ``wait``, so a signal handler may call it."""
        if not self._open.acquire(blocking=wait):
            return
        try:
            if not self._closed:
                os.write(self.write_fd, b"!")
        except BlockingIOError:
            pass
        finally:
            self._open.release()

    def drain(self):
        try:
            while os.read(self.read_fd, 4096):
                pass
        except BlockingIOError:
            pass
        messages = []
        while not self.queue.empty():
            messages.append(self.queue.get_nowait())
        return messages

    def close(self):
        with self._open:
            if self._closed:
                return
            self._closed = True
            os.close(self.read_fd)
            os.close(self.write_fd)


class Worker(threading.Thread):
    """Opens a device with ``opener()``: ("opened", key, device), or ("failed", key, error).

    For a device without ``fileno()`` it goes on reading: ("events", key, device, list),
    then ("gone", key, device, error) when the device vanished or failed while read.
    """

    def __init__(self, key, opener, mailbox):
        super().__init__(name=f"device {key}", daemon=True)
        self.key = key
        self.opener = opener
        self.mailbox = mailbox
        self.stopping = threading.Event()

    def run(self):
        try:
            device = self.opener()
            _check(device)
        except DeviceError as error:
            self.mailbox.put("failed", self.key, error)
            return
        except Exception as error:  # a device plugin's bug must not stop the daemon
            self.mailbox.put("failed", self.key, DeviceError(f"{self.key}: {type(error).__name__}: {error}"))
            return
        if self.stopping.is_set():
            device.close()
            return
        self.mailbox.put("opened", self.key, device)
        if hasattr(device, "fileno"):
            return
        failure = None
        try:
            while not self.stopping.is_set():
                events = device.read(READ_SLICE)
                if events:
                    self.mailbox.put("events", self.key, device, events)
        except DeviceError as error:
            failure = error
        except Exception as error:  # a read error never stops the daemon
            failure = DeviceError(f"{type(error).__name__}: {error}")
        device.close()
        if failure is not None:
            self.mailbox.put("gone", self.key, device, failure)

    def stop(self):
        self.stopping.set()


def _check(device):
    """Refuse, as a failed open, a device that lacks what the daemon uses (a plugin's bug)."""
    missing = [member for member in ("name", "read", "close") if not hasattr(device, member)]
    if missing or not isinstance(getattr(device, "identity", None), Identity):
        lacking = ", ".join(missing or ["an identity (trackcore.device.Identity)"])
        getattr(device, "close", lambda: None)()
        raise DeviceError(f"{type(device).__name__} is not a device: it lacks {lacking}")
