"""Modifier drags in the page, as trackball input on the bus: published here, or handed to a device daemon.

The page sends pointer positions in [-1, 1] (+y up) with the buttons held. By default the
trackball device plugin's ``move()`` turns them, in this process, into the 6-axis events a
device daemon would publish, on ``input/trackball``. With a daemon named, they go to it as
``control/<daemon>`` pointer maps instead, and it publishes them as its own device
(``input/trackball-viewer``), with its configured pipeline.
"""

from trackcore import plugins
from trackcore.bus import messages
from trackcore.bus.wire import topic_of
from trackcore.device import DeviceSpec
from trackcore.errors import ParameterError

DEVICE = "trackball"


def available():
    """True when a device plugin named ``trackball`` is registered."""
    return DEVICE in plugins.devices()


def pointer_of(data):
    """(x, y, buttons, shift, wheel) of a page's pointer event, clipped to the view; ParameterError if bad."""
    try:
        x, y = (min(1.0, max(-1.0, float(data[k]))) for k in ("x", "y"))
        buttons = int(data.get("buttons", 0)) & 0b111
        shift, wheel = bool(data.get("shift", False)), float(data.get("wheel", 0.0))
    except (KeyError, TypeError, ValueError, AttributeError):
        raise ParameterError(f"bad pointer event {data!r}") from None
    return x, y, buttons, shift, wheel


class PointerInput:
    """One page's emulated trackball; :meth:`event` publishes what a pointer event produces."""

    def __init__(self, publisher):
        self.publisher = publisher
        self.device = plugins.devices()[DEVICE].open(DeviceSpec(DEVICE, "pointer"), None)

    def event(self, data):
        """Handle ``{"x", "y", "buttons", "shift", "wheel"}`` from the page; return True if published."""
        event = self.device.move(*pointer_of(data))
        if event is None:
            return False
        self.publisher.send(topic_of("input", event.device), event.message())
        return True


class DaemonPointer:
    """One page's pointer events sent to the device daemon ``node`` as ``control/<node>``."""

    def __init__(self, publisher, node):
        self.publisher = publisher
        self.topic = topic_of("control", node)

    def event(self, data):
        x, y, buttons, shift, wheel = pointer_of(data)
        pointer = {"x": x, "y": y, "buttons": buttons, "shift": shift, "wheel": wheel}
        self.publisher.send(self.topic, messages.control(pointer=pointer))
        return True
