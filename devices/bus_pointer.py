"""Pointer events sent by a viewer over the bus drive the trackball emulation.

A viewer publishes ``control/devices`` with ``set = {"pointer": {"x": .., "y": .., "buttons": ..,
"shift": .., "wheel": ..}}`` (positions in [-1, 1], +y up; only ``x``, ``y`` and ``buttons`` are
required). The first one makes the daemon open the ``trackball-viewer`` device; each one then
moves it. A message with anything else in ``set``, or a bad value, is refused whole.
"""

import logging
import threading

from .trackball import Trackball
from trackcore.bus import Subscriber
from trackcore.device import Identity
from trackcore.errors import ParameterError

log = logging.getLogger(__name__)

KEY = ("attached", "trackball-viewer")
REQUIRED = ("x", "y", "buttons")
OPTIONAL = {"shift": False, "wheel": 0.0}


def pointer_of(settings):
    """(x, y, buttons, shift, wheel) from a ``control/devices`` ``set`` map, or ParameterError."""
    if set(settings) != {"pointer"} or not isinstance(settings["pointer"], dict):
        raise ParameterError(f"control/devices: expected only a 'pointer' map, got {sorted(settings)}")
    pointer = settings["pointer"]
    unknown = set(pointer) - set(REQUIRED) - set(OPTIONAL)
    missing = [key for key in REQUIRED if key not in pointer]
    if unknown or missing:
        raise ParameterError(f"control/devices pointer: unknown {sorted(unknown)}, missing {missing}")
    x, y, buttons = pointer["x"], pointer["y"], pointer["buttons"]
    shift, wheel = pointer.get("shift", False), pointer.get("wheel", 0.0)
    numbers = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (x, y, wheel))
    if not numbers or not isinstance(buttons, int) or isinstance(buttons, bool) or not isinstance(shift, bool):
        raise ParameterError(f"control/devices pointer: bad value in {pointer}")
    if not (-1.0 <= x <= 1.0 and -1.0 <= y <= 1.0):
        raise ParameterError(f"control/devices pointer: x and y must be in [-1, 1], got ({x}, {y})")
    return float(x), float(y), buttons, shift, float(wheel)


class ViewerPointer:
    """Listens on ``control/<node>`` in a thread and feeds a trackball that the daemon opens on demand."""

    def __init__(self, mailbox, config=None, node="devices"):
        self.mailbox = mailbox
        self.trackball = None
        self.subscriber = Subscriber([f"control/{node}"], config)
        self.stopping = threading.Event()
        self.thread = threading.Thread(target=self._listen, name="viewer pointer", daemon=True)
        self.thread.start()

    def _listen(self):
        while not self.stopping.is_set():
            message = self.subscriber.recv(0.2)
            if message is None:
                continue
            try:
                pointer = pointer_of(message["set"])
            except ParameterError as error:
                log.warning("%s", error)
                continue
            if self.trackball is None:
                identity = Identity(KEY[1], f"bus:{message.topic}", "Trackball emulation (viewer pointer)")
                self.trackball = Trackball(identity)
                self.mailbox.put("attach", KEY, lambda: self.trackball)
            self.trackball.pointer(*pointer)

    def close(self):
        self.stopping.set()
        self.thread.join(1.0)
        self.subscriber.close()
