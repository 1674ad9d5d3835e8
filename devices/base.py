"""What the built-in device plugins share: their errors, and how decoded values become events."""

import time
from dataclasses import dataclass

from trackcore.errors import DeviceError, ProtocolError
from trackcore.input import InputEvent, button_numbers


@dataclass(frozen=True)
class Reply:
    """A serial device's reply to, or acknowledgement of, a host command: its type letter and payload."""

    type: str
    payload: bytes


class DeviceGone(DeviceError):
    """A device that vanished (unplugged, port closed, read error)."""


class Device:
    """Base of the device plugins: keeps the last axes and buttons and makes events of them.

    Subclasses decode their protocol into ``_motion(raw, axes)`` and ``_buttons(mask)``;
    ``full_scale`` gives the device units that map to 1.0 on each axis.
    """

    name = ""
    full_scale = (1.0,) * 6

    def __init__(self, identity):
        self.identity = identity
        self.buttons = 0
        self.raw = (0,) * 6

    @property
    def device_id(self):
        return self.identity.device_id

    def _motion(self, raw, frame_axes):
        """An event for new motion: ``frame_axes`` are in device units, in the Spaceball frame."""
        self.raw = tuple(raw)
        axes = tuple(
            max(-1.0, min(1.0, value / scale)) for value, scale in zip(frame_axes, self.full_scale)
        )
        return InputEvent(
            device=self.device_id,
            kind="motion",
            axes=axes,
            raw=self.raw,
            buttons=self.buttons,
            stamp=time.time_ns(),
            motion=tuple(float(v) for v in frame_axes),
        )

    def _buttons(self, mask):
        """An event for a change of buttons, or None when nothing changed."""
        if mask == self.buttons:
            return None
        pressed = button_numbers(mask & ~self.buttons)
        released = button_numbers(self.buttons & ~mask)
        self.buttons = mask
        return InputEvent(
            device=self.device_id,
            kind="button",
            raw=self.raw,
            buttons=mask,
            pressed=pressed,
            released=released,
            stamp=time.time_ns(),
        )


class SerialDevice(Device):
    """A device on a serial link whose parser turns bytes into packets; ``_handle(packet)`` makes events."""

    def __init__(self, link, identity, parser):
        super().__init__(identity)
        self.link = link
        self.parser = parser

    def fileno(self):
        return self.link.fileno()

    def read(self, timeout=0.0):
        """Events decoded from what arrived within ``timeout`` seconds."""
        events = (self._handle(packet) for packet in self.parser.feed(self.link.read(timeout)))
        return [event for event in events if event is not None]

    def _handle(self, packet):
        raise NotImplementedError

    def close(self):
        self.link.close()
