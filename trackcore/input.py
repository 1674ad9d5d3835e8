"""The device-independent input event: what every 6-DOF device, real or emulated, yields.

It matches the ``input/<device>`` bus message (docs/architecture.md): ``axes`` are
normalized to [-1, 1] in the Spaceball frame (+X right, +Y up, +Z away from the user,
rotations about the same axes), ``raw`` are the device's own numbers as decoded from
the wire, ``buttons`` is the bitmask of buttons held after the event.
"""

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field

from trackcore.errors import WireError

AXES = ("tx", "ty", "tz", "rx", "ry", "rz")
ZERO = (0.0,) * 6

#: What an event reports: new motion, a change of buttons, a device opened or closed.
KINDS = ("motion", "button", "added", "removed")


@dataclass(frozen=True, slots=True)
class InputEvent:
    """One event of one input device.

    ``motion`` holds the processed axes in device units (before normalization), the
    numbers a spacenavd client would receive; ``axes`` is ``motion`` divided by the
    device's full scale and clipped to [-1, 1]. ``stamp`` is wall-clock nanoseconds.
    """

    device: str
    kind: str
    axes: tuple = ZERO
    raw: tuple = (0,) * 6
    buttons: int = 0
    pressed: tuple = ()
    released: tuple = ()
    stamp: int = 0
    motion: tuple = ZERO
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown input event kind {self.kind!r}; expected one of {KINDS}")
        if len(self.axes) != 6 or len(self.motion) != 6:
            raise ValueError("an input event has exactly 6 axes")

    def message(self) -> dict:
        """The fields of the ``input/<device>`` bus message (without the common v/src/seq)."""
        fields = asdict(self)
        fields["axes"] = list(self.axes)
        fields["raw"] = list(self.raw)
        fields["motion"] = list(self.motion)
        fields["pressed"] = list(self.pressed)
        fields["released"] = list(self.released)
        return fields

    @classmethod
    def from_message(cls, fields: Mapping) -> "InputEvent":
        """Rebuild an event from a decoded ``input/<device>`` message; WireError if it cannot be one."""
        known = {name: fields[name] for name in cls.__dataclass_fields__ if name in fields}
        try:
            for name in ("axes", "raw", "motion", "pressed", "released"):
                if name in known:
                    known[name] = tuple(known[name])
            return cls(**known)
        except (TypeError, ValueError) as error:
            raise WireError("bad_field", f"not an input event: {error}") from None


def button_numbers(mask):
    """The button numbers set in a bitmask, lowest first."""
    numbers = []
    bit = 0
    while mask:
        if mask & 1:
            numbers.append(bit)
        mask >>= 1
        bit += 1
    return tuple(numbers)
