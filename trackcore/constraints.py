"""Half-space constraints on end effectors: planar, spherical and cylindrical boundaries.

Each constraint is a signed distance d (positive on the allowed side, negative inside
the forbidden region) with its unit gradient, and a transition zone of ``thickness`` W
on the allowed side. The activity f is 0 outside the zone (d >= W) and grows with the
penetration depth p = W - d into it toward 1, leaving 0 with zero slope (C1 everywhere).

The correction blends the coach's displacement with the one that brings the effector
to the zone's outer edge, weighted by f: an effector whose coach is at distance x ends at
(1 - f) x + f W = W - g(p), its depth g(p) into the zone. f is chosen for that path: g
leaves the coach's path with its slope, bends at the constant curvature A / W after a
short ramp (the ramp makes f leave 0 with zero slope) until it runs along the boundary,
which it reaches when the coach is about 0.9 W beyond it. Stopping the effector's
approach speed v within the zone needs a curvature of at least 0.5 / W; A = 0.555 is
near that, so a joint's velocity changes by about 0.555 v^2 dt / W per frame where hard
switching jumps by the whole v. Thickness 0 is hard switching: f is a step at the boundary.
"""

import copy

import numpy as np

from trackcore.errors import ParameterError


_RAMP = 0.2  # zone thicknesses over which the path's curvature grows from 0 to A
# A, the curvature (in 1 / W) after the ramp: the positive root of r^2 A^2 + (24 - 12 r) A - 12 = 0,
# with which g reaches the boundary (g = 1) just as its slope reaches 0
_BEND = (12 * _RAMP - 24 + np.sqrt((24 - 12 * _RAMP) ** 2 + 48 * _RAMP ** 2)) / (2 * _RAMP ** 2)
_LANDED = _RAMP / 2 + 1 / _BEND  # the coach's depth into the zone (in W) from which g = W
_AFTER_RAMP = (_RAMP - _BEND * _RAMP ** 2 / 6, 1 - _BEND * _RAMP / 2)  # g and its slope at the ramp's end


def transition(distance, thickness):
    """The activity f in [0, 1) at signed ``distance`` for a zone of ``thickness`` (array in, array out)."""
    distance = np.asarray(distance, dtype=float)
    if thickness <= 0:
        return (distance < 0).astype(float)
    s = np.maximum(thickness - distance, 0.0) / thickness
    t = s - _RAMP
    bending = _AFTER_RAMP[0] + _AFTER_RAMP[1] * t - _BEND * t * t / 2
    ramp = _BEND * s * s / (6 * _RAMP)
    safe = np.where(s > 0, s, 1.0)
    return np.where(s < _RAMP, ramp, 1.0 - np.where(s < _LANDED, bending, 1.0) / safe)


def in_transition(distance, thickness):
    """Where a coach at signed ``distance`` has its trainee on the way between free and on the
    boundary: from the zone's outer edge to the depth (0.9 W beyond the boundary) at which the
    trainee lands on it. Nowhere for hard switching (thickness 0)."""
    distance = np.asarray(distance, dtype=float)
    if thickness <= 0:
        return np.zeros(distance.shape, dtype=bool)
    return (distance < thickness) & (distance > thickness * (1 - _LANDED))


def _vector(value, name):
    vector = np.asarray(value, dtype=float).reshape(-1)
    if vector.shape != (3,) or not np.all(np.isfinite(vector)):
        raise ParameterError(f"{name} must be three finite numbers, not {value!r}")
    return vector


def _unit(value, name):
    vector = _vector(value, name)
    norm = np.linalg.norm(vector)
    if norm == 0:
        raise ParameterError(f"{name} must not be the zero vector")
    return vector / norm


def _positive(value, name, allow_zero=False):
    value = float(value)
    if not np.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        raise ParameterError(f"{name} must be a finite number {'>= 0' if allow_zero else '> 0'}, not {value:g}")
    return value


class Constraint:
    """A boundary with a signed distance; subclasses define ``distance`` and ``normal_at`` (unit gradient)."""

    kind = ""

    def __init__(self, thickness):
        self.thickness = _positive(thickness, "thickness", allow_zero=True)

    def with_thickness(self, thickness):
        """The same boundary with another transition zone (0: hard switching)."""
        other = copy.copy(self)
        other.thickness = _positive(thickness, "thickness", allow_zero=True)
        return other

    def activity(self, points):
        """The transition function f at ``points`` (..., 3)."""
        return transition(self.distance(points), self.thickness)

    def describe(self):
        """Plain data for reports and ``--json``."""
        fields = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in vars(self).items()}
        return {"kind": self.kind, **fields}

    def __repr__(self):
        fields = ", ".join(f"{k}={v}" for k, v in self.describe().items() if k != "kind")
        return f"{type(self).__name__}({fields})"


class Plane(Constraint):
    """The allowed side of a plane is where ``normal`` points (a floor: normal +Y)."""

    kind = "plane"

    def __init__(self, point, normal, thickness=0.0):
        super().__init__(thickness)
        self.point = _vector(point, "plane point")
        self.normal = _unit(normal, "plane normal")

    def distance(self, points):
        return (np.asarray(points, dtype=float) - self.point) @ self.normal

    def normal_at(self, points):
        out = np.empty(np.shape(points))
        out[...] = self.normal
        return out


class Sphere(Constraint):
    """Keep effectors outside a ball (an obstacle), or ``inside`` it (a reach envelope)."""

    kind = "sphere"

    def __init__(self, center, radius, inside=False, thickness=0.0):
        super().__init__(thickness)
        self.center = _vector(center, "sphere center")
        self.radius = _positive(radius, "sphere radius")
        self.inside = bool(inside)

    def distance(self, points):
        gap = np.linalg.norm(np.asarray(points, dtype=float) - self.center, axis=-1) - self.radius
        return -gap if self.inside else gap

    def normal_at(self, points):
        return _radial(np.asarray(points, dtype=float) - self.center, self.inside)


class Cylinder(Constraint):
    """Keep effectors outside an infinite cylinder (a pole), or ``inside`` it (a tube)."""

    kind = "cylinder"

    def __init__(self, point, axis, radius, inside=False, thickness=0.0):
        super().__init__(thickness)
        self.point = _vector(point, "cylinder point")
        self.axis = _unit(axis, "cylinder axis")
        self.radius = _positive(radius, "cylinder radius")
        self.inside = bool(inside)

    def _radial(self, points):
        rel = np.asarray(points, dtype=float) - self.point
        return rel - (rel @ self.axis)[..., None] * self.axis

    def distance(self, points):
        gap = np.linalg.norm(self._radial(points), axis=-1) - self.radius
        return -gap if self.inside else gap

    def normal_at(self, points):
        return _radial(self._radial(points), self.inside)


def _radial(rel, inside):
    """Unit vectors along ``rel`` (outward), flipped for an inside constraint; any unit vector at 0."""
    norm = np.linalg.norm(rel, axis=-1, keepdims=True)
    safe = np.where(norm > 0, norm, 1.0)
    out = np.where(norm > 0, rel / safe, np.array([0.0, 1.0, 0.0]))
    return -out if inside else out


def floor(height=0.0, thickness=0.0):
    """The floor y = ``height`` (Y up): effectors must stay above it."""
    return Plane((0.0, height, 0.0), (0.0, 1.0, 0.0), thickness)


__all__ = ["Constraint", "Cylinder", "Plane", "Sphere", "floor", "in_transition", "transition"]
