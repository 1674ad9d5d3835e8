"""Paths the walking generator follows, parameterized by arc length: straight, circle, waypoints.

``Path.at(s)`` gives the ground point (x, z) and the heading (yaw about +Y, 0 facing +Z)
after ``s`` metres, ``Path.curvature(s)`` how sharply it turns there; past the end of a
waypoint path the walk goes on straight.
"""

import numpy as np
from scipy.interpolate import CubicSpline

from trackcore.errors import ParameterError

_SAMPLES_PER_METRE = 200


class Path:
    """Arc-length tables of position and heading (or a closed form for lines and circles)."""

    def __init__(self, kind, radius=None, table=None):
        self.kind, self.radius, self._table = kind, radius, table

    @classmethod
    def parse(cls, text):
        """``straight``, ``circle:R`` (R > 0 turns left, R < 0 right) or ``x,z;x,z;...`` waypoints."""
        text = (text or "straight").strip()
        if text == "straight":
            return cls("straight")
        if text.startswith("circle:"):
            try:
                radius = float(text.split(":", 1)[1])
            except ValueError:
                radius = float("nan")
            if not np.isfinite(radius) or abs(radius) < 0.5:
                raise ParameterError(f"path {text!r}: the radius must be a number of metres, |R| >= 0.5")
            return cls("circle", radius=radius)
        try:
            points = np.array([[float(v) for v in item.split(",")] for item in text.split(";") if item.strip()])
        except ValueError:
            points = np.zeros((0, 0))
        if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2:
            raise ParameterError(f"path {text!r}: expected straight, circle:R or at least two x,z;x,z points")
        return cls.through(points)

    @classmethod
    def through(cls, points):
        """A smooth path through waypoints (x, z), starting at the first one."""
        points = np.asarray(points, dtype=float)
        chord = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))]
        if np.any(np.diff(chord) <= 1e-6):
            raise ParameterError("path: two consecutive waypoints are the same point")
        spline = CubicSpline(chord, points, bc_type="natural")
        u = np.linspace(0.0, chord[-1], max(int(chord[-1] * _SAMPLES_PER_METRE), 16) + 1)
        xz = spline(u)
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(xz, axis=0), axis=1))]
        tangent = spline(u, 1)
        heading = np.unwrap(np.arctan2(tangent[:, 0], tangent[:, 1]))
        return cls("waypoints", table=(s, xz, heading))

    @property
    def length(self):
        return float(self._table[0][-1]) if self._table is not None else float("inf")

    def start(self):
        """Ground point and heading at s = 0."""
        return self.at(0.0)

    def at(self, s):
        """(x, z) and heading after ``s`` metres along the path."""
        if self.kind == "straight":
            return np.array([0.0, s]), 0.0
        if self.kind == "circle":
            r = self.radius
            angle = s / r
            return np.array([r - r * np.cos(angle), r * np.sin(angle)]), angle
        arc, xz, heading = self._table
        if s >= arc[-1]:
            yaw = heading[-1]
            return xz[-1] + (s - arc[-1]) * np.array([np.sin(yaw), np.cos(yaw)]), float(yaw)
        point = np.array([np.interp(s, arc, xz[:, 0]), np.interp(s, arc, xz[:, 1])])
        return point, float(np.interp(s, arc, heading))

    def curvature(self, s):
        """1 / radius of the turn after ``s`` metres: positive turning left, 0 going straight."""
        if self.kind == "straight":
            return 0.0
        if self.kind == "circle":
            return 1.0 / self.radius
        arc, _, heading = self._table
        if s >= arc[-1] or s < 0:
            return 0.0
        return float(np.interp(s, arc, np.gradient(heading, arc)))
