"""Trackball emulation: pointer drags become 6-DOF motion, so work goes on without a Spaceball.

A drag with the first button turns a virtual trackball (Bell's sphere-and-hyperbola, as in
most 3D viewers) and yields rotation; with Shift, or with the second button, it yields
translation in the screen plane; the wheel translates along the view axis. Pointer events
come from the viewer (``pointer()``, positions in [-1, 1] with +y up) or from a Linux
input device (``evdev:/dev/input/eventN``, needs the optional ``evdev`` package).
Screen coordinates are right-handed (+z toward the viewer); the event is in the
Spaceball frame (+z away), so z components change sign.
"""

import math
import os
import queue
from dataclasses import dataclass

from .base import Device, DeviceError, DeviceGone
from .config import daemon_settings
from trackcore.device import DeviceSpec, Identity
from trackcore.plugins import hookimpl

#: Linux input codes (linux/input-event-codes.h) the evdev source understands.
EV_SYN, EV_KEY, EV_REL = 0x00, 0x01, 0x02
REL_X, REL_Y, REL_WHEEL = 0x00, 0x01, 0x08
BTN_LEFT, BTN_RIGHT, BTN_MIDDLE = 0x110, 0x111, 0x112
KEY_LEFTSHIFT, KEY_RIGHTSHIFT = 42, 54
ROTATE, TRANSLATE = 1, 2


def sphere_point(x, y, radius=1.0):
    """Bell's virtual trackball: a sphere near the centre, a hyperbola beyond r/sqrt(2)."""
    d2 = x * x + y * y
    r2 = radius * radius
    z = math.sqrt(r2 - d2) if d2 <= r2 / 2 else r2 / (2 * math.sqrt(d2))
    return (x, y, z)


def drag_rotation(start, end):
    """The rotation vector (axis times angle, radians) turning ``start`` onto ``end`` on the trackball."""
    a, b = sphere_point(*start), sphere_point(*end)
    axis = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    norm = math.sqrt(sum(c * c for c in axis))
    if norm == 0.0:
        return (0.0, 0.0, 0.0)
    dot = sum(p * q for p, q in zip(a, b)) / (math.sqrt(sum(p * p for p in a)) * math.sqrt(sum(q * q for q in b)))
    angle = math.acos(max(-1.0, min(1.0, dot)))
    return tuple(c / norm * angle for c in axis)


@dataclass
class PointerState:
    """Where the pointer is and what it holds."""

    x: float = 0.0
    y: float = 0.0
    buttons: int = 0
    shift: bool = False


class Trackball(Device):
    """Trackball emulation: pointer drags from a viewer or an input device become 6-DOF motion.

    ``gain`` maps one screen unit (or one radian) to 1.0.

    Its ``raw`` values are the screen-frame motion in thousandths of a unit (or milliradians).
    """

    name = "trackball"
    full_scale = (1.0,) * 6

    def __init__(self, identity, gain=1.0, source=None, pixels_per_unit=400.0):
        super().__init__(identity)
        self.gain = gain
        self.source = source
        self.pixels_per_unit = pixels_per_unit
        self.state = PointerState()
        self.pending = queue.SimpleQueue()
        self._dx = self._dy = self._wheel = 0.0
        self._next_buttons = self._next_shift = None

    @classmethod
    def probe(cls, config):
        """The configured pointer devices (``trackball`` setting) that exist; none is guessed."""
        specs = daemon_settings(config).trackball
        return [DeviceSpec(cls.name, spec) for spec in specs if os.path.exists(spec.removeprefix("evdev:"))]

    @classmethod
    def open(cls, spec, config):
        """``pointer`` (events come through ``pointer()``; the spec may name its id) or ``evdev:/dev/input/eventN``."""
        if spec.path == "pointer":
            return cls(Identity(spec.device_id or "trackball", "pointer", spec.name or "Trackball emulation (pointer)"))
        if not spec.path.startswith("evdev:"):
            raise DeviceError(f"trackball {spec.path!r}: expected 'pointer' or 'evdev:/dev/input/eventN'")
        path = spec.path[len("evdev:"):]
        try:
            import evdev

            source = evdev.InputDevice(path)
        except ImportError:
            raise DeviceError("trackball from an input device needs the evdev package (pip install evdev)") from None
        except OSError as error:
            raise DeviceError(f"{path}: cannot open input device: {error.strerror}") from None
        name = path.rsplit("/", 1)[-1]
        return cls(Identity(f"trackball-{name}", path, f"Trackball emulation ({source.name})", 0), source=source)

    def pointer(self, x, y, buttons, shift=False, wheel=0.0):
        """A pointer event from a viewer (thread-safe): position in [-1, 1], buttons bit 0 = first."""
        self.pending.put((x, y, buttons, shift, wheel))

    def read(self, timeout=0.0):
        """Motion events for the pointer events that arrived within ``timeout`` seconds."""
        if self.source is not None:
            return self._read_evdev(timeout)
        events = []
        try:
            item = self.pending.get(timeout=timeout) if timeout > 0 else self.pending.get_nowait()
            while True:
                event = self.move(*item)
                if event is not None:
                    events.append(event)
                item = self.pending.get_nowait()
        except queue.Empty:
            return events

    def move(self, x, y, buttons, shift=False, wheel=0.0):
        """The motion for a pointer now at (x, y) holding ``buttons``; None when nothing moves."""
        previous = self.state
        self.state = PointerState(x, y, buttons, shift)
        mode = self._mode(previous.buttons & buttons, shift)
        translation, rotation = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        if mode == TRANSLATE:
            translation = (x - previous.x, y - previous.y, 0.0)
        elif mode == ROTATE:
            rotation = drag_rotation((previous.x, previous.y), (x, y))
        if wheel:
            translation = (translation[0], translation[1], wheel)
        screen = translation + rotation
        if not any(screen) and not (previous.buttons and not buttons):
            return None
        spaceball = tuple(self.gain * v for v in (screen[0], screen[1], -screen[2], screen[3], screen[4], -screen[5]))
        return self._motion(tuple(round(v * 1000) for v in screen), spaceball)

    @staticmethod
    def _mode(held, shift):
        if held & 0b10 or (held & 1 and shift):
            return TRANSLATE
        if held & 1:
            return ROTATE
        return None

    def apply_input(self, kind, code, value):
        """One Linux input event (type, code, value); returns the motion event at each EV_SYN."""
        if kind == EV_REL and code == REL_X:
            self._dx += value / self.pixels_per_unit
        elif kind == EV_REL and code == REL_Y:
            self._dy -= value / self.pixels_per_unit
        elif kind == EV_REL and code == REL_WHEEL:
            self._wheel += value * 0.1
        elif kind == EV_KEY and code in (BTN_LEFT, BTN_RIGHT, BTN_MIDDLE):
            bit = 1 if code == BTN_LEFT else 2
            held = self.state.buttons if self._next_buttons is None else self._next_buttons
            self._next_buttons = (held | bit) if value else (held & ~bit)
        elif kind == EV_KEY and code in (KEY_LEFTSHIFT, KEY_RIGHTSHIFT):
            self._next_shift = bool(value)
        elif kind == EV_SYN:
            return self._flush()
        return None

    def _flush(self):
        """Move the virtual cursor by the deltas since the last EV_SYN (a new drag starts at the centre)."""
        s = self.state
        buttons = s.buttons if self._next_buttons is None else self._next_buttons
        shift = s.shift if self._next_shift is None else self._next_shift
        if buttons and not s.buttons:
            self.state = PointerState(0.0, 0.0, 0, shift)
        x, y, wheel = self.state.x + self._dx, self.state.y + self._dy, self._wheel
        self._dx = self._dy = self._wheel = 0.0
        self._next_buttons = self._next_shift = None
        return self.move(x, y, buttons, shift, wheel)

    def _read_evdev(self, timeout):
        import select

        try:
            ready, _, _ = select.select([self.source.fd], [], [], timeout)
            if not ready:
                return []
            raw = list(self.source.read())
        except BlockingIOError:
            return []
        except OSError as error:
            raise DeviceGone(f"{self.identity.path}: read error: {error}") from None
        events = [self.apply_input(e.type, e.code, e.value) for e in raw]
        return [e for e in events if e is not None]

    def close(self):
        if self.source is not None:
            self.source.close()


@hookimpl
def trackcore_devices():
    return [Trackball]
