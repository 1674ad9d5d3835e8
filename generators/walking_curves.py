"""Trajectory sets that replace the model's leg and arm curves with measured ones (TOML files).

A set gives, for any of ``hip``, ``knee``, ``ankle``, ``elbow`` and ``thorax``, control
points (phase of the reference leg, degrees) of a periodic shape-preserving cubic, either
one list for every speed or lists at several normalized velocities, interpolated linearly
in RV between them, point by point (clamped outside)::

    [knee]
    points = [[0.0, 5], [0.12, 18], [0.4, 6], [0.72, 62], [0.98, 4]]

    [[ankle.by_rv]]
    rv = 0.8
    points = [[0.0, 0], [0.08, -6], [0.45, 10], [0.62, -18], [0.85, 0]]
    [[ankle.by_rv]]
    rv = 1.6
    points = [[0.0, 2], [0.08, -8], [0.45, 12], [0.60, -24], [0.85, 2]]

Every list at the several velocities of one curve must have as many points.
"""

import tomllib
from pathlib import Path

import numpy as np

from . import walking_model as model
from trackcore.errors import ParameterError

CURVES = ("hip", "knee", "ankle", "elbow", "thorax")


def _points(entry, where):
    try:
        points = [(float(t), float(v)) for t, v in entry]
    except (TypeError, ValueError):
        raise ParameterError(f"{where}: points must be [[phase, degrees], ...]") from None
    if len(points) < 2:
        raise ParameterError(f"{where}: at least two points")
    return points


class CurveSet:
    """Measured curves by name: each a function of (rv, phases) -> degrees."""

    def __init__(self, curves, source):
        self.curves, self.source = curves, source

    @classmethod
    def load(cls, path):
        path = Path(path)
        try:
            with open(path, "rb") as handle:
                data = tomllib.load(handle)
        except OSError as error:
            raise ParameterError(f"{path}: {error.strerror or error}") from None
        except tomllib.TOMLDecodeError as error:
            raise ParameterError(f"{path}: {error}") from None
        unknown = sorted(set(data) - set(CURVES))
        if unknown:
            raise ParameterError(f"{path}: unknown curve(s) {', '.join(unknown)} (known: {', '.join(CURVES)})")
        curves = {}
        for name, entry in data.items():
            where = f"{path}: [{name}]"
            if "points" in entry:
                curves[name] = [(None, _points(entry["points"], where))]
            elif "by_rv" in entry:
                table = sorted((float(row["rv"]), _points(row["points"], where)) for row in entry["by_rv"])
                if len({len(points) for _, points in table}) != 1:
                    raise ParameterError(f"{where}: every by_rv list must have as many points")
                curves[name] = table
            else:
                raise ParameterError(f"{where}: needs points = [...] or [[{name}.by_rv]] tables")
        return cls(curves, str(path))

    def points(self, name, rv):
        """The control points of ``name`` at ``rv`` (None if the set does not replace it)."""
        table = self.curves.get(name)
        if table is None:
            return None
        if table[0][0] is None or len(table) == 1:
            return table[0][1]
        speeds = np.array([r for r, _ in table])
        points = np.array([points for _, points in table])  # (speeds, points, 2)
        return [(float(np.interp(rv, speeds, points[:, k, 0])), float(np.interp(rv, speeds, points[:, k, 1])))
                for k in range(points.shape[1])]

    def replace(self, curves, rv, phase):
        """``curves`` (name -> degrees at ``phase``) with this set's curves put in."""
        for name in self.curves:
            curves[name] = model.periodic_curve(self.points(name, rv), phase)
        return curves
