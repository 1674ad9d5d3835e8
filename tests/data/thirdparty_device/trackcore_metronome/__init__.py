"""A third-party input device (test data): a metronome whose one axis steps forward at each tick, and
whose one button is pressed and released at each tick."""

import time

from trackcore import DeviceSpec, Identity, InputEvent, hookimpl


class Metronome:
    """A metronome ticking ``rate`` times a second: axis tx counts the ticks (in device units)."""

    name = "metronome"
    rate = 20.0
    full_scale = (1000.0,) * 6

    def __init__(self, identity):
        self.identity = identity
        self.ticks = 0
        self.next_tick = time.monotonic()

    @classmethod
    def probe(cls, config):
        return [DeviceSpec(cls.name, "metronome:0", "Metronome", "metronome-0")]

    @classmethod
    def open(cls, spec, config):
        return cls(Identity(spec.device_id, spec.path, spec.name, buttons=1))

    def read(self, timeout=0.0):
        wait = self.next_tick - time.monotonic()
        if wait > timeout:
            time.sleep(timeout)
            return []
        time.sleep(max(0.0, wait))
        self.next_tick += 1.0 / self.rate
        self.ticks += 1
        device, now = self.identity.device_id, time.time_ns()
        return [InputEvent(device, "motion", motion=(float(self.ticks), 0.0, 0.0, 0.0, 0.0, 0.0),
                           raw=(self.ticks, 0, 0, 0, 0, 0), stamp=now),
                InputEvent(device, "button", buttons=1, pressed=(0,), stamp=now),
                InputEvent(device, "button", buttons=0, released=(0,), stamp=now)]

    def close(self):
        pass


@hookimpl
def trackcore_devices():
    return [Metronome]
