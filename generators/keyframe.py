"""The keyframe generator: key poses (time -> DOF values) interpolated by the track machinery.

Keys come from Python (``Keyframe.from_keys``) or from a TOML/JSON file naming, per DOF,
``[[time_s, degrees], ...]`` (translations in the figure's length unit)::

    [keys]
    "r_shoulder.flexion" = [[0, 0], [1, 80], [2, 80]]
    "pelvis.ty" = [[0, 0], [1, -0.05]]

Every DOF not keyed holds 0. Slopes follow the ``slope`` parameter (a track slope mode).
"""

import math

import numpy as np

from trackcore.errors import ParameterError, TrackError
from trackcore.generator import Generator
from trackcore.params import Param, Schema, read_values
from trackcore.plugins import hookimpl
from trackcore.sequence import Sequence
from trackcore.track import SlopeMode, Track


def read_keys(path):
    """DOF -> [(time, value), ...] from the ``keys`` table of a TOML or JSON file."""
    keys = read_values(path, table="keys")
    if not keys:
        raise ParameterError(f"{path}: expected a table 'keys' of DOF = [[time, value], ...]")
    try:
        return {str(dof): [(float(t), float(v)) for t, v in pairs] for dof, pairs in keys.items()}
    except (TypeError, ValueError):
        raise ParameterError(f"{path}: every key must be a pair [time, value]") from None


class Keyframe(Generator):
    """Key poses interpolated by Hermite tracks."""

    name = "keyframe"
    summary = "interpolate key poses (time -> DOF values) from a TOML/JSON file or Python"
    params = Schema(
        Param("keys", str, None, help="TOML or JSON file with a [keys] table of DOF = [[time s, value], ...]"),
        Param("slope", str, "clamped", choices=tuple(m.name.lower() for m in SlopeMode if m != SlopeMode.FREE),
              help="slope mode of every key"),
        Param("degrees", bool, True, help="rotation values in the keys are degrees (else radians)"),
        Param("loop", bool, False, help="repeat the keyed span"),
    )

    def __init__(self, hierarchy=None, keys=None, **params):
        self._given = keys
        super().__init__(hierarchy, **params)

    @classmethod
    def from_keys(cls, hierarchy, keys, **params):
        """A keyframe generator on ``hierarchy`` from DOF -> [(time, value), ...] in Python."""
        return cls(hierarchy, keys=keys, **params)

    def start(self):
        h = self.hierarchy
        keys = self._given if self._given is not None else (
            read_keys(self.values["keys"]) if self.values["keys"] else None)
        if not keys:
            raise ParameterError("keyframe: no keys (give keys=FILE, or keys from Python)")
        unknown = [dof for dof in keys if dof not in h.dofs]
        if unknown:
            raise ParameterError(f"keyframe: {h.name} has no DOF {', '.join(map(repr, unknown))}")
        self.dofs = list(h.dofs)
        self.keyed = list(keys)
        tracks = {}
        for dof, pairs in keys.items():
            times = [t for t, _ in pairs]
            values = np.array([v for _, v in pairs], dtype=float)
            if self.values["degrees"] and h.is_rotational(dof):
                values = np.radians(values)
            try:
                tracks[dof] = Track(times, values, modes=self.values["slope"])
            except TrackError as error:
                raise ParameterError(f"keyframe: {dof}: {error}") from None
        self.sequence = Sequence.from_tracks(tracks)
        self.columns = h.dof_index(self.keyed)

    @property
    def duration(self):
        return self.sequence.end

    def step(self, t, dt, inputs):
        if self.values["loop"] and self.sequence.duration > 0:
            t = self.sequence.start + math.fmod(t - self.sequence.start, self.sequence.duration)
        values = np.zeros(len(self.dofs))
        velocities = np.zeros(len(self.dofs))
        values[self.columns] = self.sequence.sample([t], self.keyed)[0]
        velocities[self.columns] = self.sequence.sample([t], self.keyed, derivative=True)[0]
        return values, velocities


@hookimpl
def trackcore_generators():
    return [Keyframe]
