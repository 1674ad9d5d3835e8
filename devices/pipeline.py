"""The processing chain of every device: dead zone -> axis map -> invert -> sensitivity -> dominant axis.

Each step is a plain function on six values in device units, testable alone; the
:class:`Pipeline` runs them in that order (spacenavd's order) and also applies the
button map and the button actions. Sensitivity is multiplied in single precision as
spacenavd does, so a spacenavd client truncating ``motion`` gets the same integers.
"""

import dataclasses
import struct
import time

from trackcore.input import button_numbers

ACTIONS = ("sensitivity-up", "sensitivity-down", "sensitivity-reset", "toggle-rotation", "toggle-translation")
SENSITIVITY_STEP = {"sensitivity-up": 1.1, "sensitivity-down": 0.9}


def dead_zone(values, thresholds):
    """Zero every value whose magnitude is below its axis's threshold."""
    return [0.0 if abs(v) < t else v for v, t in zip(values, thresholds)]


def map_axes(values, axis_map):
    """Move device axis ``i`` to output axis ``axis_map[i]``; -1 drops it."""
    out = [0.0] * 6
    for value, target in zip(values, axis_map):
        if target >= 0:
            out[target] = value
    return out


def invert(values, inverted):
    """Negate the output axes flagged in ``inverted``."""
    return [-v if flag else v for v, flag in zip(values, inverted)]


def _single(values):
    """``values`` rounded to single precision."""
    layout = f"={len(values)}f"
    return struct.unpack(layout, struct.pack(layout, *values))


def scale(values, sensitivity, axis_sensitivity):
    """Multiply by the global, then the per-axis sensitivity, rounding each product to
    single precision as spacenavd's float arithmetic does."""
    (global_sens,) = _single([sensitivity])
    gains = _single(axis_sensitivity)
    scaled = _single([v * global_sens for v in _single(values)])
    return list(_single([v * g for v, g in zip(scaled, gains)]))


def dominant(values, full_scale):
    """Keep only the axis with the largest magnitude relative to its full scale."""
    strongest = max(range(6), key=lambda i: abs(values[i]) / full_scale[i])
    return [v if i == strongest else 0.0 for i, v in enumerate(values)]


def remap_buttons(mask, button_map):
    """Move each pressed button through ``button_map`` (buttons not in it stay where they are)."""
    out = 0
    for number in button_numbers(mask):
        out |= 1 << button_map.get(number, number)
    return out


class Pipeline:
    """One device's chain with its live state: current sensitivity and the rotation/translation toggles."""

    def __init__(self, settings, full_scale):
        self.settings = settings
        self.full_scale = tuple(settings.full_scale or full_scale)
        self.sensitivity = settings.sensitivity
        self.rotation = True
        self.translation = True
        self.buttons = 0
        self.last_motion = None

    def reconfigure(self, settings):
        """Take new settings (after SIGHUP); the toggles are kept, the sensitivity is reset."""
        self.settings = settings
        self.full_scale = tuple(settings.full_scale or self.full_scale)
        self.sensitivity = settings.sensitivity

    def axis_gains(self):
        gains = list(self.settings.axis_sensitivity)
        for i in range(3):
            gains[i] *= self.translation
            gains[i + 3] *= self.rotation
        return gains

    def motion(self, values):
        """The chain on six values in device units (the Spaceball frame)."""
        s = self.settings
        values = dead_zone(values, s.dead_zone)
        values = map_axes(values, s.axis_map)
        values = invert(values, s.invert)
        values = scale(values, self.sensitivity, self.axis_gains())
        if s.dominant_axis:
            values = dominant(values, self.full_scale)
        return values

    def normalized(self, values):
        return tuple(max(-1.0, min(1.0, v / f)) for v, f in zip(values, self.full_scale))

    def process(self, event):
        """The processed event, or None when nothing is left to deliver (an action button)."""
        if event.kind == "motion":
            values = self.motion(event.motion)
            self.last_motion = dataclasses.replace(
                event, motion=tuple(values), axes=self.normalized(values), buttons=self.buttons
            )
            return self.last_motion
        if event.kind == "button":
            return self._buttons(event)
        return event

    def _buttons(self, event):
        s = self.settings
        for number in event.pressed:
            if number in s.button_actions:
                self._act(s.button_actions[number])
        kept = 0
        for number in button_numbers(event.buttons):
            if number not in s.button_actions:
                kept |= 1 << number
        mask = remap_buttons(kept, s.button_map)
        if mask == self.buttons:
            return None
        pressed, released = button_numbers(mask & ~self.buttons), button_numbers(self.buttons & ~mask)
        self.buttons = mask
        last = self.last_motion
        return dataclasses.replace(
            event, buttons=mask, pressed=pressed, released=released,
            axes=last.axes if last else event.axes, motion=last.motion if last else event.motion,
        )

    def _act(self, action):
        if action in SENSITIVITY_STEP:
            self.sensitivity *= SENSITIVITY_STEP[action]
        elif action == "sensitivity-reset":
            self.sensitivity = self.settings.sensitivity
        elif action == "toggle-rotation":
            self.rotation = not self.rotation
            self.translation = self.translation or not self.rotation
        elif action == "toggle-translation":
            self.translation = not self.translation
            self.rotation = self.rotation or not self.translation

    def repeated(self):
        """The last motion again, freshly stamped, for a puck held still off-centre (None at rest)."""
        last = self.last_motion
        if last is None or not any(last.motion):
            return None
        return dataclasses.replace(last, stamp=time.time_ns())

