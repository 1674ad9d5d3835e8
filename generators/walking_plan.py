"""The plan of the planted walk: the least change of the model's curves that lets its feet stay put.

Played as they are with the stance foot held (the body moved over it, the motion root on
the foot), the model's joint curves leave the leading heel 5 to 12 cm above the floor at its
heel strike (RV 1 to 3 on the humanoid: the trailing knee is still nearly straight there)
and sweep the legs further or less far than the timing laws' stride. This module finds, once
per parameter set, periodic corrections of a straight walk that make it consistent:

- each leg's hip, knee and ankle flexion, a function of the leg's own phase;
- the pelvis's pitch ``rho`` (it repeats every step) and list ``lam`` (the second step's is
  the first's mirrored), the trunk and the legs keeping their own attitude;

such that the body, moved over the root foot (rolling about the heel, then about the toe tip,
passing flat at rest, the toes flexing as it rolls: :mod:`generators.walking_leg`), puts the
other heel down at rest, heel first, on the floor at the law's stride; the trailing toe tip
stays on its footprint until its toe-off, the heel off the floor; a swinging foot leaves and
meets the floor curving up, never sliding along it, and keeps above it; and the deviations,
weighted a little tighter than the measure's bars (hip 0.5, knee 1.8, ankle 3 degrees) and capped
softly at a few degrees, the pelvis's corrections and its acceleration, are least. The
corrections are periodic cubic B-splines (:func:`basis`), found by Levenberg-Marquardt in the
sagittal plane (each leg in its own plane, its hip placed by the pelvis's torsion, tilt and
list), the conditions' weights raised stage by stage until they hold.

What the plane leaves (3D, turns, changes of speed), and the swinging foot's way off and onto
the floor, are the generator's (:mod:`generators.walking`).
"""

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import BSpline

from .walking_leg import flat_pass, toe_roll, toe_swing

KNOTS = 32  # spline coefficients of each leg correction over a cycle (the pelvis's: half as many)
SAMPLES = 64  # samples of the half cycle the residuals are taken at
WEIGHTS = (0.5, 1.8, 3.0)  # degrees of hip, knee and ankle deviation that cost as much (the bars: 1 / 2 / 3 RMS)
CAP = 4.0  # degrees: beyond this a deviation costs as its fourth power
CAP_WEIGHT = 5.0  # and this much
APPROACH = 8.0  # Ht per cycle^2: a swinging heel before its strike, a toe tip after its toe-off, keep
                # at least this times the square of the time to (or from) the floor above it (ours),
CONE = 2.0  # and this times how far they are from their footprint along the floor (so they never slide on it),
CLEARANCE = 0.012  # of Ht: up to this height
HEEL_FIRST = math.radians(8)  # a heel strikes with its foot at least this much toe-up (so it rolls from the heel)
TOES = math.radians(3)  # and a trailing foot stays at least this much on its toes (its heel off the floor)
PELVIS_WEIGHTS = (0.3, 0.2)  # cost of a degree of pelvis pitch and of list, against the hip's 1
ACCELERATION_WEIGHT = 5e-3  # cost of the pelvis's acceleration, per m/s^2
SMOOTHNESS = 3e-4  # cost of a correction's curvature, per degree per cycle^2
_CONTACT, _RATE, _TURN = 1000.0, 100.0, 30.0  # the conditions' residual scales: per m, m/s, rad
STAGES = (1.0, 10.0, 100.0)  # and how the contacts' are raised (those of the swing stay soft)
PASS_TIME = 0.03  # s: a stance foot's flat pass lasts at least about this (three frames at 100 Hz, ours)
WIDENINGS = 2  # times at most the plan is solved again with a flat pass widened to last that long


def _knots(count):
    return np.arange(-3, count + 4) / count


def basis(phases, count, derivative=0):
    """Periodic cubic B-spline basis (period 1) of ``count`` coefficients at ``phases``: (len, count)."""
    spline = BSpline(_knots(count), np.eye(count + 3), 3, extrapolate="periodic")
    full = spline(np.mod(phases, 1.0), derivative)
    full[:, :3] += full[:, count:]
    return full[:, :count]


def _mirrored(b):
    """A basis of functions whose second half cycle is the first's negated."""
    half = b.shape[1] // 2
    return b[:, :half] - b[:, half:]


def _spline(coefficients):
    """A periodic BSpline (period 1) with ``coefficients`` (count, ...)."""
    extended = np.concatenate([coefficients, coefficients[:3]])
    return BSpline(_knots(coefficients.shape[0]), extended, 3, extrapolate="periodic")


@dataclass(frozen=True)
class Plan:
    """Periodic corrections (radians) of the model's curves (see the module docstring).

    ``legs`` (KNOTS, 3): hip, knee and ankle corrections of a leg, over its own phase;
    ``rho`` (KNOTS // 2,): the pelvis's pitch, over a step; ``lam`` (KNOTS // 2,): its list
    over the first step (the second's is the opposite); ``width``: the stance foot's flat pass
    (:func:`flat_pass`); ``report``: what the solve reached.
    """

    legs: np.ndarray
    rho: np.ndarray
    lam: np.ndarray
    width: float
    report: dict
    _spline: BSpline = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        pelvis = np.stack([np.r_[self.rho, self.rho], np.r_[self.lam, -self.lam]], -1)
        object.__setattr__(self, "_spline", _spline(np.concatenate([self.legs, pelvis], -1)))

    def blend(self, other, weight):
        """This plan moved ``weight`` of the way to ``other`` (the coefficients are linear)."""
        def mix(a, b):
            return a + (b - a) * weight
        return Plan(mix(self.legs, other.legs), mix(self.rho, other.rho), mix(self.lam, other.lam),
                    mix(self.width, other.width), other.report)

    def at(self, phase):
        """The corrections at the reference ``phase``: the right leg's and the left leg's (hip, knee,
        ankle: each at its own phase), and the pelvis's (rho, lam)."""
        both = self._spline(np.mod([phase, phase + 0.5], 1.0))
        return both[0, :3], both[1, :3], both[0, 3:]


def _rotate(angle, vector):
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * vector[0] - s * vector[1], s * vector[0] + c * vector[1]], -1)


def _segment(angle, length):
    """A segment hanging from a joint, turned forward by ``angle``: (forward, up)."""
    return np.stack([length * np.sin(angle), -length * np.cos(angle)], -1)


class _Problem:
    """The plan's residuals at the spline coefficients ``z``, and their Jacobian.

    The right leg is the root over the first half cycle (its heel strikes at 0); the left leg
    is the trailing foot until its toe-off, then swings and strikes at 0.5, where the next half
    cycle repeats this one mirrored. Each sample gives ten rows: the trailing tip's place or the
    swinging heel's and tip's heights (2), the capped deviations (6), the root's ankle as it
    bends to pass flat (1), the trailing foot's pitch (1). Seven more samples, around the strike
    and the toe-off, give the strike's place and rest and the feet's curving off and onto the floor.
    """

    def __init__(self, curves, geometry, timing, contact, ht, toe_limit, width):
        self.stance, self.cycle = contact, timing.cycle
        self.stride = timing.relative_length * ht
        self.toe_limit, self.width = toe_limit, width
        self.step, self.bend = 1e-4, 2e-3  # phase steps of the strike's velocity and of the accelerations
        self.weight = 1.0
        n = SAMPLES
        toe_off = self.stance - 0.5
        phases = np.r_[np.arange(n) / (2 * n), 0.5, 0.5 - self.step, 0.5 - self.bend, 0.5 - 2 * self.bend,
                       toe_off, toe_off + self.bend, toe_off + 2 * self.bend]
        right, left = curves(phases), curves(phases + 0.5)
        self.at = {  # what each sample is evaluated with
            "model_r": np.radians(np.stack([right["hip"], right["knee"], right["ankle"]], -1)),
            "model_l": np.radians(np.stack([left["hip"], left["knee"], left["ankle"]], -1)),
            "tilt": np.radians(right["tilt"]), "list": np.radians(right["list"]),
            "torsion": -np.radians(right["torsion"]),
            "trailing": (phases + 0.5) % 1.0 < self.stance,
            "heel_margin": APPROACH * ht * np.clip(0.5 - phases, 0.0, None) ** 2,
            "tip_margin": APPROACH * ht * np.clip(phases + 0.5 - self.stance, 0.0, None) ** 2,
        }
        self.phases = phases
        g = geometry
        self.hip_r, self.hip_l = g.hip * [-1.0, 1.0, 1.0], g.hip
        self.thigh, self.shank = g.thigh, g.shank
        self.heel, self.ball, self.tip = (np.array([p[2], p[1]]) for p in (g.heel, g.ball, g.tip))
        self.flat_tip = self.ball + self.tip - self.heel  # the toe tip from the heel, foot flat
        self.clearance, self.approach = CLEARANCE * ht, APPROACH * ht
        k, h = KNOTS, KNOTS // 2
        self.bases = [basis(phases, k), basis(phases + 0.5, k), basis(2 * phases, h), _mirrored(basis(phases, k))]
        self.size = 3 * k + 2 * h
        self.linear = self._linear_rows()
        self.normal_linear = self.linear.T @ self.linear

    def _block(self, j):
        """(basis, first column) of sample unknown ``j``: 0-2 right leg, 3-5 left leg, 6 rho, 7 lam."""
        k, h = KNOTS, KNOTS // 2
        if j < 6:
            return self.bases[j // 3], (j % 3) * k
        return self.bases[j - 4], 3 * k + (j - 6) * h

    def _linear_rows(self):
        """Rows linear in ``z``: the weighted deviations and the curvatures, over a whole cycle."""
        k, h = KNOTS, KNOTS // 2
        grid = np.arange(2 * SAMPLES) / (2 * SAMPLES)
        degrees = math.degrees(1.0)
        leg, leg_curve = basis(grid, k), basis(grid, k, 2)
        pelvis = [(basis(2 * grid, h), basis(2 * grid, h, 2) * 4),
                  (_mirrored(basis(grid, k)), _mirrored(basis(grid, k, 2)))]
        blocks = []
        rooted = np.where(grid < 0.5, 0.0, 1.0)[:, None]  # the root's ankle, over the first half: see rows()
        for j, weight in enumerate(WEIGHTS):
            value = leg * (rooted if j == 2 else 1.0)
            blocks += [(j * k, value * degrees / weight), (j * k, leg_curve * degrees * SMOOTHNESS)]
        for j, ((value, curve), weight) in enumerate(zip(pelvis, PELVIS_WEIGHTS)):
            blocks += [(3 * k + j * h, value * degrees * weight), (3 * k + j * h, curve * degrees * SMOOTHNESS)]
        rows = []
        for start, block in blocks:
            row = np.zeros((len(grid), self.size))
            row[:, start:start + block.shape[1]] = block
            rows.append(row)
        return np.vstack(rows) / math.sqrt(len(grid))

    def samples(self, z):
        """The unknowns at each sample (see :meth:`_block`)."""
        columns = []
        for j in range(8):
            b, start = self._block(j)
            columns.append(b @ z[start:start + b.shape[1]])
        return np.stack(columns, -1)

    def _hip(self, local, tilt, lam, at):
        """Forward and up offset of a hip joint from the pelvis, turned by its torsion, tilt and list."""
        c, s = np.cos(at["list"] + lam), np.sin(at["list"] + lam)
        x, y = c * local[0] - s * local[1], s * local[0] + c * local[1]
        y, z = np.cos(tilt) * y - np.sin(tilt) * local[2], np.sin(tilt) * y + np.cos(tilt) * local[2]
        return np.stack([-np.sin(at["torsion"]) * x + np.cos(at["torsion"]) * z, y], -1)

    def walk(self, v, at):
        """The walk at samples ``v`` (evaluated with ``at``), rooted on the right foot: the pelvis, the
        left heel and toe tip and pitch, and how the root's ankle bends to pass flat."""
        tilt, lam = at["tilt"] + v[:, 6], v[:, 7]
        angles = at["model_r"] + v[:, :3]
        thigh = -tilt + angles[:, 0]
        shank = thigh - angles[:, 1]
        chain = shank + angles[:, 2]
        pitch = flat_pass(chain, self.width)
        on_heel = -_rotate(pitch, self.heel)
        on_toes = self.flat_tip - _rotate(pitch - toe_roll(pitch, self.toe_limit), self.tip) - _rotate(pitch, self.ball)
        ankle = np.where((pitch >= 0)[:, None], on_heel, on_toes)
        pelvis = ankle - _segment(shank, self.shank) - _segment(thigh, self.thigh) - self._hip(self.hip_r, tilt, lam, at)
        angles = at["model_l"] + v[:, 3:6]
        thigh_l = -tilt + angles[:, 0]
        shank_l = thigh_l - angles[:, 1]
        pitch_l = shank_l + angles[:, 2]
        ankle_l = (pelvis + self._hip(self.hip_l, tilt, lam, at) + _segment(thigh_l, self.thigh)
                   + _segment(shank_l, self.shank))
        heel_l = ankle_l + _rotate(pitch_l, self.heel)
        toe_l = np.where(at["trailing"], toe_roll(pitch_l, self.toe_limit), toe_swing(pitch_l, self.toe_limit))
        tip_l = ankle_l + _rotate(pitch_l, self.ball) + _rotate(pitch_l - toe_l, self.tip)
        return pelvis, heel_l, tip_l, pitch_l, pitch - chain

    def rows(self, v, at=None):
        """The ten rows of each sample of ``v``, and the pelvis positions (what couples samples)."""
        at = self.at if at is None else at
        pelvis, heel, tip, pitch_l, dwell = self.walk(v, at)
        half, w = self.stride / 2, self.weight
        heel_gap = heel[:, 1] - np.minimum(at["heel_margin"] + CONE * np.abs(heel[:, 0] - half), self.clearance)
        tip_gap = tip[:, 1] - np.minimum(at["tip_margin"] + CONE * np.abs(tip[:, 0] - self.flat_tip[0] + half),
                                         self.clearance)
        above = np.minimum(np.stack([heel_gap, tip_gap], -1), 0.0)
        trailing = at["trailing"]
        held = np.where(trailing[:, None], tip - self.flat_tip - [-half, 0.0], above) * _CONTACT * w
        deviations = v[:, :6] + np.stack([0 * dwell, 0 * dwell, dwell] + [0 * dwell] * 3, -1)
        capped = CAP_WEIGHT * (np.degrees(deviations) / CAP) ** 2 / math.sqrt(2 * SAMPLES)
        ankle = np.degrees(deviations[:, 2:3]) / WEIGHTS[2] / math.sqrt(2 * SAMPLES)  # as the root has it
        on_toes = np.where(trailing, np.minimum(-TOES - pitch_l, 0.0), 0.0)[:, None] * _TURN
        return np.concatenate([held, capped, ankle, on_toes], -1), pelvis

    def events(self, v):
        """The strike's and the toe-off's rows from the seven samples after the half cycle's: ``v``
        (7, 8), or many such sets at once (B, 7, 8) giving (B, rows)."""
        many = v.reshape(-1, 7, 8)
        at = {k: np.tile(a[SAMPLES:], (len(many),) + (1,) * (a.ndim - 1)) for k, a in self.at.items()}
        _, heel, tip, pitch_l, _ = self.walk(many.reshape(-1, 8), at)
        heel, tip, pitch_l = heel.reshape(-1, 7, 2), tip.reshape(-1, 7, 2), pitch_l.reshape(-1, 7)
        half, w = self.stride / 2, self.weight
        out = np.concatenate([(heel[:, 0] - [half, 0.0]) * _CONTACT * w,
                              (heel[:, 0] - heel[:, 1]) / (self.step * self.cycle) * _RATE * w,
                              self._rising(heel[:, 0] - 2 * heel[:, 2] + heel[:, 3]),
                              self._rising(tip[:, 4] - 2 * tip[:, 5] + tip[:, 6]),
                              np.minimum(pitch_l[:, :1] - HEEL_FIRST, 0.0) * _TURN], -1)
        return out if v.ndim == 3 else out[0]

    def _rising(self, difference):
        """Rows that are 0 while a foot at rest on the floor leaves it (or meets it) curving up at least
        2 APPROACH, CONE times faster than along (``difference`` (B, 2): its second difference over
        ``bend``), weighed as the height it would lack a hundredth of a cycle away."""
        acceleration = difference / self.bend ** 2
        up, along = acceleration[:, 1], acceleration[:, 0]
        gaps = np.stack([up - 2 * self.approach, up - CONE * np.abs(along)], -1)
        return np.minimum(gaps, 0.0) * _CONTACT * 0.5 * 0.01 ** 2

    def coupled(self, pelvis):
        """The pelvis's acceleration over the half cycle (the next half is this one a step on)."""
        n = SAMPLES
        ahead = np.r_[pelvis[1:], pelvis[:1] + [self.stride / 2, 0.0]]
        behind = np.r_[pelvis[-1:] - [self.stride / 2, 0.0], pelvis[:-1]]
        return (ahead - 2 * pelvis + behind) / (self.cycle / (2 * n)) ** 2 * ACCELERATION_WEIGHT

    def residuals(self, z):
        v = self.samples(z)
        n = SAMPLES
        rows, pelvis = self.rows(v[:n], {k: a[:n] for k, a in self.at.items()})
        return np.r_[rows.ravel(), self.coupled(pelvis).ravel(), self.events(v[n:])]

    def jacobian(self, z):
        """The half cycle's rows depend each on its sample's unknowns only (8 perturbed walks, then the
        bases); the events' rows on seven samples, perturbed one unknown at a time."""
        v = self.samples(z)
        n, eps = SAMPLES, 1e-7
        at = {k: a[:n] for k, a in self.at.items()}
        base, pelvis = self.rows(v[:n], at)
        d_rows = np.empty(base.shape + (8,))
        d_pelvis = np.empty(pelvis.shape + (8,))
        for j in range(8):
            w = v[:n].copy()
            w[:, j] += eps
            rows, moved = self.rows(w, at)
            d_rows[..., j], d_pelvis[..., j] = (rows - base) / eps, (moved - pelvis) / eps
        jac = self._to_coefficients(d_rows, slice(0, n)).reshape(-1, self.size)
        jp = self._to_coefficients(d_pelvis, slice(0, n))
        ahead, behind = np.concatenate([jp[1:], jp[:1]]), np.concatenate([jp[-1:], jp[:-1]])
        ja = (ahead - 2 * jp + behind) / (self.cycle / (2 * n)) ** 2 * ACCELERATION_WEIGHT
        events = self.events(v[n:])
        moved = np.repeat(v[n:][None], 56, axis=0)
        moved.reshape(56, 56)[np.arange(56), np.arange(56)] += eps  # each of the 7 x 8 unknowns in turn
        d_events = ((self.events(moved) - events) / eps).reshape(7, 8, -1)
        je = np.zeros((len(events), self.size))
        for j in range(8):
            b, start = self._block(j)
            je[:, start:start + b.shape[1]] += d_events[:, j].T @ b[n:]
        return np.concatenate([jac, ja.reshape(-1, self.size), je])

    def _to_coefficients(self, d, samples):
        """(samples, rows, 8) derivatives by the sample unknowns -> (samples, rows, size) by coefficients."""
        out = np.zeros(d.shape[:2] + (self.size,))
        for j in range(8):
            b, start = self._block(j)
            out[..., start:start + b.shape[1]] += d[..., j, None] * b[samples][:, None, :]
        return out

    def crossing_rate(self, z):
        """How fast (rad/s) the root's leg rolls its foot through flat, where it is within the width."""
        v = self.samples(z)[:SAMPLES]
        angles = self.at["model_r"][:SAMPLES] + v[:, :3]
        chain = angles @ [1.0, -1.0, 1.0] - self.at["tilt"][:SAMPLES] - v[:, 6]
        rate = np.gradient(chain, self.phases[:SAMPLES]) / self.cycle
        near = np.abs(chain) < self.width
        return float(np.abs(rate[near]).max()) if near.any() else 0.0

    def cost(self, z, residual):
        return residual @ residual + z @ self.normal_linear @ z


def solve(curves, geometry, timing, contact, ht, toe_limit, width, start=None, iterations=30):
    """The plan for ``curves`` (phases -> the model's trajectories in degrees, as the generator
    personifies them) on a leg of ``geometry`` with ``timing`` (the laws; the stride RLc Ht), each
    foot on the floor from its heel strike for ``contact`` of the cycle, the toes flexing up to
    ``toe_limit``, the stance foot passing flat by :func:`flat_pass` of at least ``width``, and
    wider where its leg rolls it faster, so that it takes PASS_TIME; from the plan ``start`` if given."""
    problem = _Problem(curves, geometry, timing, contact, ht, toe_limit, width)
    z = np.zeros(problem.size) if start is None else _unpack(start)
    for widening in range(WIDENINGS + 1):
        for weight in STAGES:
            problem.weight = weight
            z = _least_squares(problem, z, iterations)
        wanted = problem.crossing_rate(z) * PASS_TIME
        if widening == WIDENINGS or wanted <= 1.05 * problem.width:
            break
        problem = _Problem(curves, geometry, timing, contact, ht, toe_limit, wanted)
    return _pack(z, problem)


def _least_squares(problem, z, iterations):
    """Levenberg-Marquardt from ``z``."""
    residual = problem.residuals(z)
    now, damping = problem.cost(z, residual), 1e-3
    for _ in range(iterations):
        jac = problem.jacobian(z)
        normal = jac.T @ jac + problem.normal_linear
        gradient = jac.T @ residual + problem.normal_linear @ z
        while True:
            trial = z + np.linalg.solve(normal + damping * np.diag(np.diag(normal)), -gradient)
            trial_residual = problem.residuals(trial)
            then = problem.cost(trial, trial_residual)
            if then < now or damping > 1e6:
                break
            damping *= 10
        if then >= now:
            break
        done = now - then < 1e-6 * now
        z, residual, now, damping = trial, trial_residual, then, max(damping / 10, 1e-7)
        if done:
            break
    return z


def _unpack(plan):
    return np.concatenate([plan.legs.T.ravel(), plan.rho, plan.lam])


def _pack(z, problem):
    k, h, n = KNOTS, KNOTS // 2, SAMPLES
    problem.weight = 1.0
    v = problem.samples(z)
    rows, _ = problem.rows(v[:n], {key: a[:n] for key, a in problem.at.items()})
    events = problem.events(v[n:])
    held = rows[problem.at["trailing"][:n], :2]
    report = {"contact": float(np.abs(held).max() / _CONTACT) if held.size else 0.0,
              "strike": float(np.abs(events[:2]).max() / _CONTACT),
              "strike_speed": float(np.abs(events[2:4]).max() / _RATE)}
    return Plan(z[:3 * k].reshape(3, k).T.copy(), z[3 * k:3 * k + h].copy(), z[3 * k + h:].copy(),
                problem.width, report)
