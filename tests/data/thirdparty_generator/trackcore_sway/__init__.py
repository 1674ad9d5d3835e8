"""A third-party generator: the figure's pelvis sways sideways, a sine of given amplitude and frequency."""

import math

from trackcore import Generator, Param, Schema, hookimpl


class Sway(Generator):
    """Sway the pelvis from side to side."""

    name = "sway"
    params = Schema(
        Param("amplitude", float, 0.05, low=0, high=0.5, unit="m", help="how far the pelvis goes each way"),
        Param("frequency", float, 0.5, low=0, high=5, low_open=True, unit="Hz", help="sways per second"),
    )

    def start(self):
        self.dofs = list(self.hierarchy.dofs)
        self.column = self.dofs.index("pelvis.tx")

    def step(self, t, dt, inputs):
        values = [0.0] * len(self.dofs)
        velocities = [0.0] * len(self.dofs)
        w = 2 * math.pi * self.values["frequency"]
        values[self.column] = self.values["amplitude"] * math.sin(w * t)
        velocities[self.column] = self.values["amplitude"] * w * math.cos(w * t)
        return values, velocities


@hookimpl
def trackcore_generators():
    return [Sway]
