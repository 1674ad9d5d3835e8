"""Modifier drags in the page become ``input/trackball`` events, through the trackball device plugin.

The page sends pointer positions in [-1, 1] (+y up) with the buttons held; the plugin's
``move()`` turns them into the same 6-axis events a device daemon would publish, so a
generator listening to ``input/trackball`` cannot tell the page from a real trackball.
"""

from trackcore import plugins
from trackcore.bus.wire import topic_of
from trackcore.errors import ParameterError

DEVICE = "trackball"


def available():
    """True when a device plugin named ``trackball`` is registered."""
    return DEVICE in plugins.devices()


class PointerInput:
    """One page's emulated trackball; :meth:`event` publishes what a pointer event produces."""

    def __init__(self, publisher):
        self.publisher = publisher
        self.device = plugins.devices()[DEVICE].open("pointer")
        self.sent = 0

    def event(self, data):
        """Handle ``{"x", "y", "buttons", "shift", "wheel"}`` from the page; return True if published."""
        try:
            x, y = (min(1.0, max(-1.0, float(data[k]))) for k in ("x", "y"))
            buttons = int(data.get("buttons", 0)) & 0b111
            shift, wheel = bool(data.get("shift", False)), float(data.get("wheel", 0.0))
        except (KeyError, TypeError, ValueError):
            raise ParameterError(f"bad pointer event {data!r}") from None
        event = self.device.move(x, y, buttons, shift, wheel)
        if event is None:
            return False
        self.publisher.send(topic_of("input", event.device), event.message())
        self.sent += 1
        return True
