"""The global walking model's laws and trajectories (``shared/specs/walking-model.md``), as functions.

Everything here is a pure function of the normalized velocity ``rv``, the step-length
factor ``lam`` and the phase ``t`` in [0, 1) of the reference (right) leg; angles come in
degrees in the model's own conventions, translations in fractions of Ht. Mapping onto a
skeleton and planting the feet are the generator's job (:mod:`generators.walking`).
"""

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from trackcore.errors import ParameterError

RV_MAX = 3.0


@dataclass(frozen=True)
class Timing:
    """Durations of one cycle (s) and its relative length RLc = Lc / Ht."""

    rv: float
    relative_length: float
    cycle: float
    support: float
    balance: float
    double_support: float

    @property
    def stance_fraction(self):
        return self.support / self.cycle


def check_rv(rv):
    """``rv`` as a float, or a ParameterError when outside the model's domain (0, 3]."""
    if not (isinstance(rv, (int, float)) and math.isfinite(rv) and 0 < rv <= RV_MAX):
        raise ParameterError(f"normalized velocity RV = {rv!r} is outside (0, {RV_MAX:g}] "
                             "(RV = V / Ht, the walking model's domain)")
    return float(rv)


def timing(rv, lam=1.0):
    """The timing laws: RLc = lam 1.346 sqrt(RV), Dc = RLc / RV, Ds = 0.752 Dc - 0.143, ..."""
    rv = check_rv(rv)
    relative_length = lam * 1.346 * math.sqrt(rv)
    cycle = relative_length / rv
    support = 0.752 * cycle - 0.143
    double_support = 0.252 * cycle - 0.143
    if double_support <= 0:
        raise ParameterError(f"RV = {rv:g} with step-length factor {lam:g} leaves no double support "
                             f"(cycle {cycle:.3f} s): that is running, not walking")
    return Timing(rv, relative_length, cycle, support, cycle - support, double_support)


def gait_class(rv):
    """'a' below RV 0.5, 'b' below 1.3, 'c' up to 3."""
    return "a" if rv < 0.5 else "b" if rv < 1.3 else "c"


def _k(rv):
    return (rv - 1.3) / 1.7


def _q(rv):
    return (rv - 0.5) / 0.8


# -- control points of the legs and arms (t, degrees) ----------------------------------
def hip_points(rv):
    c = gait_class(rv)
    if c == "a":
        return [(-0.1, 50 * rv), (0.5, -30 * rv), (0.9, 50 * rv)]
    if c == "b":
        return [(-0.1, 25.0), (0.5, -15.0), (0.9, 25.0)]
    k = _k(rv)
    return [(0.2 * k - 0.1, 5 * k + 25), (0.5, -15.0), (0.9, 6 * k + 25)]


def knee_points(rv):
    c = gait_class(rv)
    if c == "a":
        return [(0.17, 3.0), (0.40, 3.0), (0.75, 140 * rv), (1.0, 3.0)]
    if c == "b":
        return [(0.17, 3.0), (0.40, 3.0), (0.75, 70.0), (1.0, 3.0)]
    k = _k(rv)
    return [(0.17 - 0.05 * k, 3 + 22 * k), (0.40, 3.0), (0.75 - 0.05 * k, 70 - 5 * k), (1.0 - 0.03 * k, 3 + 3 * k)]


def ankle_points(rv, stance_fraction):
    c, x4 = gait_class(rv), stance_fraction
    if c == "a":
        return [(0.0, -3.0), (0.08, -30 * rv - 3), (0.5, 22 * rv - 3), (x4, -34 * rv - 3), (0.85, -3.0)]
    if c == "b":
        return [(0.0, -3.0), (0.08, -18.0), (0.5, 8.0), (x4, -20.0), (0.85, -3.0)]
    k = _k(rv)
    return [(0.0, 5 * k - 3), (0.08, 4 * k - 18), (0.5 - 0.1 * k, 8 - 3 * k), (x4, -20 - 8 * k), (0.85, 5 * k - 3)]


def thorax_points(rv):
    return [(0.1, 4 / 3 * rv), (0.4, -4.5 / 3 * rv), (0.6, -4 / 3 * rv), (0.9, 4.5 / 3 * rv)]


def elbow_points(rv):
    c = gait_class(rv)
    if c == "a":
        return [(0.05, 6 * rv + 3), (0.5, 34 * rv + 3), (0.9, 10 * rv + 3)]
    if c == "b":
        q = _q(rv)
        return [(0.05, 8 * q + 6), (0.5 + 0.01 * q, 24 * q + 20), (0.9, 9 * q + 8)]
    k = _k(rv)
    return [(0.05, 14 - 6 * k), (0.51 + 0.04 * k, 44 + 26 * k), (0.9 - 0.1 * k, 17 - 6 * k)]


@functools.lru_cache(maxsize=512)
def _periodic(points):
    """A shape-preserving cubic through ``points`` repeated with period 1 (pchip on [-1, 2))."""
    folded = {}
    for t, v in points:
        folded.setdefault(round(t % 1.0, 12), v)
    base = sorted(folded.items())
    x = np.array([t + shift for shift in (-1, 0, 1) for t, _ in base])
    y = np.array([v for _ in range(3) for _, v in base])
    return PchipInterpolator(x, y, extrapolate=False)


def periodic_curve(points, t):
    """Values at phases ``t`` (any array) of the periodic pchip through ``points``."""
    return _periodic(tuple((float(a), float(b)) for a, b in points))(np.mod(t, 1.0))


def periodic_slope(points, t):
    """d/dt of :func:`periodic_curve` (degrees per cycle)."""
    return _periodic(tuple((float(a), float(b)) for a, b in points)).derivative()(np.mod(t, 1.0))


# -- the closed-form trajectories ------------------------------------------------------
def _amplitude(rv, high, low_factor):
    return high if rv > 0.5 else low_factor * rv * (1 - rv)


def pelvis_vertical(rv, t):
    a = 0.015 * rv
    return -a + a * np.sin(2 * np.pi * (2 * t - 0.35))


def pelvis_lateral(rv, t):
    """Toward the model's +y (left) when positive: the caller picks the stance side's sign."""
    return _amplitude(rv, 0.032, 0.128) * np.sin(2 * np.pi * (t - 0.1))


def pelvis_forward(rv, t, stance_fraction):
    return _amplitude(rv, 0.021, 0.084) * np.sin(2 * np.pi * (2 * t + 2 * (0.625 - stance_fraction)))


def pelvis_tilt(rv, t):
    a = _amplitude(rv, 2.0, 8.0)
    return -a + a * np.sin(2 * np.pi * (2 * t - 0.1))


def pelvis_list(rv, t):
    a, t = 1.66 * rv, np.mod(t, 1.0)
    return np.select(
        [t < 0.15, t < 0.5, t < 0.65],
        [-a + a * np.cos(2 * np.pi * 10 / 3 * t),
         -a - a * np.cos(2 * np.pi * 10 / 7 * (t - 0.15)),
         a - a * np.cos(2 * np.pi * 10 / 3 * (t - 0.5))],
        a + a * np.cos(2 * np.pi * 10 / 7 * (t - 0.65)))


def pelvis_torsion(rv, t):
    return -4 * rv * np.cos(2 * np.pi * t)


def shoulder_flexion(rv, t):
    a = 9.88 * rv
    return 3 - a / 2 - a * np.cos(2 * np.pi * t)


def trajectories(rv, t, lam=1.0):
    """Every trajectory at phases ``t`` of the reference leg: a dict name -> array (degrees or Ht)."""
    x4 = timing(rv, lam).stance_fraction
    return {
        "vertical": pelvis_vertical(rv, t), "lateral": pelvis_lateral(rv, t),
        "forward": pelvis_forward(rv, t, x4), "tilt": pelvis_tilt(rv, t), "list": pelvis_list(rv, t),
        "torsion": pelvis_torsion(rv, t), "hip": periodic_curve(hip_points(rv), t),
        "knee": periodic_curve(knee_points(rv), t), "ankle": periodic_curve(ankle_points(rv, x4), t),
        "thorax": periodic_curve(thorax_points(rv), t), "shoulder": shoulder_flexion(rv, t),
        "elbow": periodic_curve(elbow_points(rv), t),
    }
