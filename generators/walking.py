"""The walking generator: the global walking model on the built-in humanoid, with planted feet.

The model (:mod:`generators.walking_model`) gives every joint curve as a function of the
cycle phase and the normalized velocity RV. This generator advances the phase by
``dt / Dc`` (never from absolute time, so speed changes are smooth) and, with
``feet = "planted"`` (the default), plants the feet the way TRACK does: the motion root is
the stance foot, and the body moves over it.

- The coach is the model's curves corrected by the plan (:mod:`generators.walking_plan`):
  the least change of the leg curves and of the pelvis's pitch and list that lets a straight
  walk put its feet down at the timing laws' stride and keep them there. Plans for the model's
  own curves come from a grid shipped with the package (:mod:`generators.walking_plan_grid`),
  others are solved at start and in the background (:mod:`generators.walking_planner`).
- The stance foot that struck last is the root: it rolls on its footprint (about the heel,
  then about the toe tip) as the coach's leg angles roll it, and the pelvis is placed where
  that leg, at the coach's hip, knee and ankle, puts it (:func:`walking_leg.rooted`). The
  knee is never solved from a distance, so a straight knee cannot snap.
- The trailing foot, in double support, is held on its footprint by the closed-form leg IK,
  rising further onto its toes where its ankle would come nearly out of reach.
- What the plan's plane leaves (3D, turns, changes of speed) is taken up in time, by quintic
  easings of the swinging leg: from its toe-off it eases from where the IK left it back to
  the coach, and before its heel strike it eases to where its heel meets the floor at rest
  (predicted at the strike); after the strike that easing fades out of the stance leg. A
  swinging heel or toe tip that would still dip below the floor is lifted smoothly.

docs/generators.md has the measured slip, penetration, smoothness and deviations.
"""

import functools
import math

import numpy as np

from . import walking_leg as leg
from . import walking_model as model
from . import walking_plan, walking_plan_grid
from .walking_planner import Planner
from .walking_curves import CurveSet
from .walking_path import Path
from trackcore.errors import ParameterError
from trackcore.generator import Generator
from trackcore.kinematics import positions
from trackcore.params import Param, Schema
from trackcore.plugins import hookimpl

ANGLES = ("tilt", "list", "torsion", "hip", "knee", "ankle", "thorax", "shoulder", "elbow")
TRANSLATIONS = ("vertical", "lateral", "forward")
SIDES = ("r", "l")
_PHASE_OF = {"r": 0.0, "l": 0.5}
GRAVITY = 9.81  # m/s^2
RELEASE = 0.3  # of the swing: how long a foot takes after toe-off to ease back onto the coach (ours)
LANDING = 0.4  # of the swing: how long before its heel strike a foot eases onto its landing (ours)
SETTLE = 0.12  # of the cycle: how long after the strike the landing's easing fades from the leg (ours)
PLANE = ("yaw", "roll", "thigh", "shank", "pitch", "toe")  # a leg in plane coordinates (walking_leg.planar)
LANDED = (0, 1, 2, 3, 5)  # the leg DOFs the landing eases: hip flexion, abduction, rotation, knee, inversion
LIFT = 0.15  # m a radian: how much a swinging foot rises as its knee bends and its thigh rises by half as much
CATCH_UP = 0.3  # how much of its lead on (or lag behind) its footprint on the path a landing takes back
MOST = 0.03  # m: at most
MAX_ROLL = math.radians(20)  # how far a stance leg's plane may roll to keep the pelvis over the path
MAX_STEP = 0.05  # rad: the largest change of a landing in one Newton step
NEWTON_STEPS = 2  # Newton steps a frame at most (each costs about 2 ms: a step stays within a frame at 100 Hz)
MAX_LANDING = (1.0, 10.0)  # rad, rad a cycle: and the largest landing, its values and its rates
_STEP = 1e-4  # of the cycle: the phase step velocities are predicted with
_TOE_LIMIT = math.radians(60)
PASS = math.radians(6)  # a stance foot passes flat at rest within about this much of flat at RV 1,
PASS_GROWTH = 1.7  # and as (Dc at RV 1 / Dc) to this power at other speeds, as its roll quickens (ours)
LINGER = 0.012  # of the cycle: how long a foot arriving at rest, or leaving from it, stays within 1 mm of
# the floor; the toe-off comes earlier by twice as much, so the support seen keeps the law's (ours)
REACH_EASE = 0.99  # of the leg's reach: a held trailing ankle nearer its hip than this is where the roll puts it;
REACH_MOST = 0.999  # farther, its foot rises onto its toes so that it is never farther than this (knee 5 deg),
REACH_BLEND = 0.04  # this bound coming in over this much of the cycle after the other foot's strike, and going
                    # out over as much before its own toe-off (ours)
FLOOR_MARGIN = 1e-4  # m: a swinging foot's heel and toe tip keep at least this above the floor,
FLOOR_SOFTNESS = 1e-3  # m: eased in over about this much (see _floor_lift),
FLOOR_EASE = 0.02  # of the cycle: both growing from 0 at toe-off and strike over about this (ours)
RISE, RISE_MOST = 2.0, 3e-3  # a toe tip leaving the floor rises at least twice as far as it moves along, up to 3 mm


def _schema():
    gains = [Param(f"{name}_gain", float, 1.0, low=0, high=3, help=f"gain of the {name} trajectory")
             for name in TRANSLATIONS + ANGLES]
    offsets = [Param(f"{name}_offset", float, 0.0, low=-30, high=30, unit="deg",
                     help=f"offset added to the {name} trajectory") for name in ANGLES]
    return Schema(
        Param("speed", float, None, low=0, low_open=True, unit="m/s", help="walking speed V; overrides rv"),
        Param("rv", float, 1.0, low=0, high=model.RV_MAX, low_open=True, unit="1/s",
              help="normalized velocity RV = V / Ht"),
        Param("step_length", float, 1.0, low=0.8, high=1.2, help="step-length factor lambda"),
        Param("path", str, "straight", help="straight, circle:R (R < 0 turns right) or x,z;x,z;... metres"),
        Param("curves", str, None, help="TOML file of measured leg and arm curves replacing the model's "
                                        "(see generators/walking_curves.py)"),
        Param("lean", bool, True, help="lean into turns by atan(V^2 / (g R))"),
        Param("feet", str, "planted", choices=("planted", "model"),
              help="planted: the stance foot is the motion root, the body moves over it; "
                   "model: the model's joint curves as they are (the feet slide and sink)"),
        Param("smoothing", float, 0.3, low=0, high=5, unit="s",
              help="time constant with which speed and personification changes take effect"),
        *gains, *offsets)


@functools.cache
def _grid():
    """The shipped plans (:mod:`generators.walking_plan_grid`), or None where the file is missing."""
    try:
        return walking_plan_grid.PlanGrid.load()
    except FileNotFoundError:
        return None


class Ease:
    """A quintic from (value, rate) at phase ``begin`` to (value, rate) at ``end``, rates per cycle,
    its second derivative 0 at both ends (so it leaves the curvature of what it is added to there:
    a heel that meets the floor curving up still does)."""

    def __init__(self, begin, end, start, start_rate, stop, stop_rate):
        self.begin, self.length = begin, end - begin
        self.ends = [np.asarray(v, dtype=float) for v in (start, start_rate, stop, stop_rate)]

    def covers(self, phase):
        return 0.0 <= phase - self.begin <= self.length

    def __call__(self, phase):
        u = min(max((phase - self.begin) / self.length, 0.0), 1.0)
        h01 = u ** 3 * (10 - 15 * u + 6 * u ** 2)
        h00, h10 = 1 - h01, u - u ** 3 * (6 - 8 * u + 3 * u ** 2)
        h11 = -u ** 3 * (4 - 7 * u + 3 * u ** 2)
        a, da, b, db = self.ends
        return h00 * a + h10 * self.length * da + h01 * b + h11 * self.length * db


class _Foot:
    """One foot: its footprint while in stance, the easing it is in, its last solutions."""

    def __init__(self, side):
        self.side = side
        self.stance = True
        self.heel = np.zeros(3)  # the footprint: the heel's place on the floor
        self.yaw = 0.0
        self.ease = None  # an Ease over the leg's own phase: of its DOFs in swing, of its plane coordinates in stance
        self.landing = np.zeros((2, len(leg.LEG_DOFS)))  # the landing's values and rates (DOFs) at the strike
        self.lean = 0.0  # how its leg's plane was rolled, as the root, at the last step
        self.left_from = np.zeros(3)  # where its toe tip left the floor at its last toe-off


class Walking(Generator):
    """Walking along a path at a speed, with the model's trajectories and planted feet."""

    name = "walking"
    summary = "walk at a speed (m/s) or normalized velocity RV along a straight line, a circle or waypoints"
    params = _schema()

    # -- set-up ---------------------------------------------------------------------
    def start(self):
        h = self.hierarchy
        self.dofs = list(h.dofs)
        self.geom = leg.LegGeometry.of(h)
        rest = positions(h, np.zeros((1, len(h.dofs))), ["l_hip", "l_heel"])[0]
        self.ht = float(rest[0, 1] - rest[1, 1])
        self.pelvis_rest = np.array(h.node("pelvis").offset, dtype=float)
        self.columns = h.dof_position
        self.path = Path.parse(self.values["path"])
        self.measured = CurveSet.load(self.values["curves"]) if self.values["curves"] else None
        self.current = self._targets(self.values)
        self.phase, self.s = 0.0, 0.0
        if self.values["feet"] == "planted":
            self.planner = Planner(self.solve_plan, _grid(), self._on_grid, self._plan_key)
            self.plan = self.planner.start(self.current)
            self._plant_initial_feet()

    def set(self, **params):
        """Change parameters while walking; a new ``rv`` replaces a ``speed`` given before."""
        changes = self.params.changes(params)
        fixed = [name for name in ("path", "curves", "feet") if name in changes]
        if fixed:
            raise ParameterError(f"walking: {', '.join(fixed)} cannot change while walking; reset instead")
        if "rv" in changes and "speed" not in changes:
            changes["speed"] = None
        targets = self._targets({**self.values, **changes})
        self.values.update(changes)
        if self.values["feet"] == "planted":
            self.planner.change(targets)

    def targets_of(self, **params):
        """The numeric parameters of this walk with ``params`` changed (see :meth:`_targets`)."""
        return self._targets({**self.values, **self.params.changes(params)})

    def _targets(self, values):
        """The numeric parameters the walk eases toward; checks the speed against the model's domain."""
        rv = values["speed"] / self.ht if values["speed"] is not None else values["rv"]
        if not 0 < rv <= model.RV_MAX:
            raise ParameterError(
                f"speed {values['speed']:g} m/s is RV = {rv:.3g} for this figure (Ht = {self.ht:.3f} m); "
                f"the walking model covers 0 < RV <= {model.RV_MAX:g}, that is up to "
                f"{model.RV_MAX * self.ht:.2f} m/s")
        model.timing(rv, values["step_length"])
        targets = {"rv": rv, "step_length": values["step_length"]}
        targets.update({k: v for k, v in values.items() if k.endswith(("_gain", "_offset"))})
        return targets

    def _ease(self, dt):
        targets = self._targets(self.values)
        tau = self.values["smoothing"]
        weight = 1.0 if tau == 0 else 1.0 - math.exp(-dt / tau)
        self.current = {k: self.current[k] + (v - self.current[k]) * weight for k, v in targets.items()}
        if self.values["feet"] == "planted":
            self.plan = self.planner.step(self.current, weight)

    def _on_grid(self, targets):
        """Whether the shipped grid holds the plan for ``targets``: the model's own curves, unpersonified,
        on a figure of the humanoid's proportions."""
        grid = _grid()
        return (grid is not None and self.measured is None
                and grid.fits(walking_plan_grid.proportions(self.geom, self.ht))
                and all(v == (1.0 if k.endswith("_gain") else 0.0) for k, v in targets.items()
                        if k.endswith(("_gain", "_offset"))))

    def _plan_key(self, targets):
        if self.measured is not None:
            return None
        return tuple(sorted(targets.items())) + tuple(walking_plan_grid.proportions(self.geom, self.ht))

    def solve_plan(self, targets, start=None):
        """The plan for the parameters ``targets`` (see :mod:`generators.walking_plan`), from the plan ``start``."""
        def curves(phases):
            return self._curves(phases, targets)
        timing = model.timing(targets["rv"], targets["step_length"])
        return walking_plan.solve(curves, self.geom, timing, timing.stance_fraction - 2 * LINGER, self.ht,
                                  _TOE_LIMIT, self._width(timing), start=start)

    # -- the model pose ----------------------------------------------------------------
    @property
    def rv(self):
        return self.current["rv"]

    @property
    def speed(self):
        return self.current["rv"] * self.ht

    def timing(self):
        return model.timing(self.current["rv"], self.current["step_length"])

    def _curves(self, phase, current=None):
        """Personified trajectories at the reference leg's ``phase`` (degrees, fractions of Ht)."""
        c = self.current if current is None else current
        raw = model.trajectories(c["rv"], phase, c["step_length"])
        if self.measured is not None:
            raw = self.measured.replace(raw, c["rv"], phase)
        return {name: np.asarray(raw[name]) * c[f"{name}_gain"] + c.get(f"{name}_offset", 0.0) for name in raw}

    def _lean(self, s):
        """How far the body leans into the turn at ``s``: atan(V^2 / (g R)), when ``lean`` is on."""
        if not self.values["lean"]:
            return 0.0
        return math.atan(self.speed ** 2 * self.path.curvature(s) / GRAVITY)

    def _model_values(self, phase, ground, heading, lean=0.0):
        """DOF values of the model pose (pelvis from the path, leaning ``lean`` rad into a left turn)
        at ``phase``; returns (values, right, left)."""
        both = self._curves(np.array([phase, phase + 0.5]))
        right, left = ({name: c[k] for name, c in both.items()} for k in (0, 1))
        values = np.zeros(len(self.dofs))
        col = self.columns
        yaw = np.array([np.sin(heading), np.cos(heading)])
        lateral = -right["lateral"] * self.ht  # toward the stance leg: the right one early in the cycle
        forward = right["forward"] * self.ht
        x = ground[0] + forward * yaw[0] + lateral * yaw[1]
        z = ground[1] + forward * yaw[1] - lateral * yaw[0]
        values[col["pelvis.tx"]], values[col["pelvis.tz"]] = x - self.pelvis_rest[0], z - self.pelvis_rest[2]
        values[col["pelvis.torsion"]] = heading - math.radians(right["torsion"])
        values[col["pelvis.tilt"]] = math.radians(right["tilt"])
        values[col["pelvis.list"]] = math.radians(right["list"]) - lean
        values[col["thorax.torsion"]] = -math.radians(right["thorax"])
        for side, curves in (("r", right), ("l", left)):
            values[col[f"{side}_hip.flexion"]] = math.radians(curves["hip"])
            values[col[f"{side}_knee.flexion"]] = math.radians(curves["knee"])
            values[col[f"{side}_ankle.flexion"]] = math.radians(curves["ankle"])
            values[col[f"{side}_shoulder.flexion"]] = math.radians(curves["shoulder"])
            values[col[f"{side}_elbow.flexion"]] = math.radians(curves["elbow"])
        return values, right, left

    def _pelvis_rotation(self, values):
        col = self.columns
        return (leg.ry(values[col["pelvis.torsion"]]) @ leg.rx(values[col["pelvis.tilt"]])
                @ leg.rz(values[col["pelvis.list"]]))

    def _leg_angles(self, values, side):
        return np.array([values[self.columns[f"{side}_{name}"]] for name in leg.LEG_DOFS])

    def _model_pose(self):
        """The model as it is: its curves, the pelvis at Tv above the height where the heel strikes the floor."""
        ground, heading = self.path.at(self.s)
        values, right, _ = self._model_values(self.phase, ground, heading, self._lean(self.s))
        strike, strike_curves, _ = self._model_values(0.0, np.zeros(2), 0.0)
        origin = self.pelvis_rest * [1.0, 0.0, 1.0] + [strike[self.columns["pelvis.tx"]], 0.0,
                                                       strike[self.columns["pelvis.tz"]]]
        heel = leg.forward(self.geom, "r", self._pelvis_rotation(strike), origin, self._leg_angles(strike, "r"))["heel"]
        base = -heel[1] - strike_curves["vertical"] * self.ht
        values[self.columns["pelvis.ty"]] = base + right["vertical"] * self.ht - self.pelvis_rest[1]
        return values

    # -- the coach: the model's curves with the plan's corrections ------------------------
    def _coach(self, phase, s):
        """The coach at ``phase`` after ``s`` metres: DOF values (the legs and the pelvis's place not set),
        the pelvis rotation, each leg in plane coordinates (:data:`PLANE`), its plane the heading's,
        leaning with the body into a turn, and where the pelvis is across the path (point, left, offset:
        the model's sway)."""
        ground, heading = self.path.at(s)
        lean = self._lean(s)
        values, right, _ = self._model_values(phase, ground, heading, lean)
        right_leg, left_leg, (rho, lam) = self.plan.at(phase)
        col = self.columns
        values[col["pelvis.tilt"]] += rho
        values[col["pelvis.list"]] += lam
        values[col["lumbar.flexion"]] = -rho  # the trunk keeps the model's pitch and list
        values[col["lumbar.lateral"]] = lam
        tilt = values[col["pelvis.tilt"]]
        legs = {}
        for side, deviation in zip(SIDES, (right_leg, left_leg)):
            hip, knee, ankle = (values[col[f"{side}_{name}.flexion"]] + d
                                for name, d in zip(("hip", "knee", "ankle"), deviation))
            thigh = hip - tilt
            legs[side] = np.array([heading, -lean, thigh, thigh - knee, thigh - knee + ankle, 0.0])
        point = np.array([ground[0], 0.0, ground[1]])
        across = np.array([math.cos(heading), 0.0, -math.sin(heading)])
        return values, self._pelvis_rotation(values), legs, (point, across, 0.0)

    # -- the planted pose -------------------------------------------------------------
    def _leg_phase(self, side, phase):
        return (phase + _PHASE_OF[side]) % 1.0

    def _contact(self):
        """The part of the cycle a foot rests on the floor: the law's support less the two moments it
        spends within a hair of the floor, arriving at rest and leaving from it (:data:`LINGER`)."""
        return self.timing().stance_fraction - 2 * LINGER

    def _root(self, phase):
        """The foot the body moves over: of the feet in stance, the one that struck last."""
        down = [side for side in SIDES if self.feet[side].stance]
        return min(down, key=lambda side: self._leg_phase(side, phase))

    def _width(self, timing=None):
        """How near flat a stance foot comes to rest as it passes flat (:func:`walking_leg.flat_pass`)."""
        return PASS * (model.timing(1.0).cycle / (timing or self.timing()).cycle) ** PASS_GROWTH

    def _pose(self, phase, s, landing=None, place_trailing=False):
        """The planted pose at ``phase``: (values, pelvis rotation, pelvis position, leg angles, root).

        ``landing`` replaces the swinging foot's landing at its strike (values, rates) for a
        prediction (:meth:`_predict_landing`); ``place_trailing`` first puts the trailing foot's
        footprint where the coach's leg puts its toe tip.
        """
        values, pelvis_r, coach, across = self._coach(phase, s)
        root = self._root(phase)
        foot = self.feet[root]
        root_phase = self._leg_phase(root, phase)
        c = coach[root].copy()
        if foot.ease is not None and foot.ease.covers(root_phase):
            c += foot.ease(root_phase)
        c[4] = float(leg.flat_pass(c[4], self.plan.width))
        c[5] = float(leg.toe_roll(c[4], _TOE_LIMIT))
        legs = {}
        legs[root], pelvis_p = self._rooted(root, pelvis_r, c, across)
        other = "l" if root == "r" else "r"
        other_phase = self._leg_phase(other, phase)
        if self.feet[other].stance:
            if place_trailing:
                self._place(other, pelvis_r, pelvis_p, coach[other])
            legs[other] = self._held(other, pelvis_r, pelvis_p, coach[other], root_phase, other_phase)
        else:
            legs[other] = self._swinging(other, other_phase, pelvis_r, coach[other], landing)
            if landing is None:  # a prediction of the landing sees the leg as it would go
                legs[other] = self._above_floor(other, other_phase, pelvis_r, pelvis_p, legs[other])
        col = self.columns
        for side, a in legs.items():
            for name, value in zip(leg.LEG_DOFS, a):
                values[col[f"{side}_{name}"]] = value
        values[col["pelvis.tx"]], values[col["pelvis.ty"]], values[col["pelvis.tz"]] = pelvis_p - self.pelvis_rest
        return values, pelvis_r, pelvis_p, legs, root

    def _rooted(self, side, pelvis_r, c, across):
        """The root leg, its plane rolled so the pelvis is where the path has it across (``across``), and
        the pelvis: the body over its foot (:func:`walking_leg.rooted`)."""
        foot = self.feet[side]
        point, unit, offset = across

        def miss(roll):
            angles, pelvis_p, _ = leg.rooted(self.geom, side, pelvis_r, foot.heel, foot.yaw, roll, *c[2:])
            return unit @ (pelvis_p - point) - offset, angles, pelvis_p

        roll = foot.lean
        for _ in range(6):
            gap, angles, pelvis_p = miss(roll)
            if abs(gap) < 1e-12:
                break
            slope = (miss(roll + 1e-7)[0] - gap) / 1e-7
            if abs(slope) < 1e-12:  # on the roll's bound, where rolling further moves nothing
                break
            roll = float(np.clip(roll - gap / slope, -MAX_ROLL, MAX_ROLL))
        foot.lean = roll
        return angles, pelvis_p

    def _place(self, side, pelvis_r, pelvis_p, coach):
        """Put a footprint where the coach's leg, hung from the pelvis and rolled as a stance foot rolls,
        puts its foot."""
        foot = self.feet[side]
        foot.yaw = float(coach[0])
        pitch = float(leg.flat_pass(coach[4], self.plan.width))
        c = np.r_[coach[:4], pitch, leg.toe_roll(pitch, _TOE_LIMIT)]
        reached = leg.forward(self.geom, side, pelvis_r, pelvis_p, leg.planar(side, pelvis_r, *c))
        heel = reached["heel"] if pitch >= 0 else reached["tip"] - leg.sole(self.geom, foot.yaw)
        foot.heel = heel * [1.0, 0.0, 1.0]

    def _held(self, side, pelvis_r, pelvis_p, coach, root_phase, leg_phase):
        """The trailing leg, its foot held on its footprint and rolled as the root's is (see :meth:`_pose`).
        Where the coach's roll would put its ankle nearly out of the leg's reach, the foot rises further
        onto its toes instead, so the ankle's distance from the hip eases onto a bound just short of the
        reach (:func:`_within_reach`) and the knee never snaps straight; the bound comes in over
        REACH_BLEND of the cycle from the other foot's strike (at ``root_phase`` 0), when this foot
        stops being the root, so the leg leaves the root's pose smoothly, and goes out over as much
        before its toe-off (at ``leg_phase`` = the contact), so the foot leaves the floor as the plan lifts it."""
        foot = self.feet[side]
        hip = pelvis_p + pelvis_r @ self.geom.hip_of(side)

        def target(pitch):
            toe = float(leg.toe_roll(pitch, _TOE_LIMIT))
            rotation = leg.foot_rotation(foot.yaw, pitch)
            if pitch >= 0:
                ankle = foot.heel - rotation @ self.geom.heel
            else:
                ankle = (foot.heel + leg.sole(self.geom, foot.yaw)
                         - rotation @ (self.geom.ball + leg.rx(toe) @ self.geom.tip))
            return ankle, rotation, toe

        pitch = float(leg.flat_pass(coach[4], self.plan.width))
        ankle, rotation, toe = target(pitch)
        reach = self.geom.reach
        distance = float(np.linalg.norm(ankle - hip)) / reach
        contact = self._contact()
        blend = (Ease(0.0, REACH_BLEND, 0.0, 0.0, 1.0, 0.0)(root_phase)
                 * Ease(contact - REACH_BLEND, contact, 1.0, 0.0, 0.0, 0.0)(leg_phase))
        wanted = distance + blend * (_within_reach(distance) - distance)
        if pitch < 0 and wanted < distance:
            for _ in range(8):  # Newton on the pitch, the distance falling as the foot rises onto its toes
                moved = float(np.linalg.norm(target(pitch - 1e-6)[0] - hip)) / reach
                slope = (distance - moved) / 1e-6
                if slope <= 1e-9 or abs(distance - wanted) < 1e-12:
                    break
                pitch -= (distance - wanted) / slope
                ankle, rotation, toe = target(pitch)
                distance = float(np.linalg.norm(ankle - hip)) / reach
        return leg.inverse(self.geom, side, pelvis_r, pelvis_p, ankle, rotation, toe)[0]

    def _free(self, side, leg_phase, pelvis_r, coach):
        """A swinging leg as the coach has it, in its plane, its toes kept up while the foot points down
        (they clear the floor) and eased level before it lands; in a turn the inner leg, its hip lower
        as the body leans, bends more at mid-swing by as much."""
        contact = self._contact()
        begin = 1.0 - LANDING * (1.0 - contact)
        landed = Ease(begin, 1.0, 0.0, 0.0, 1.0, 0.0)(leg_phase) if leg_phase >= begin else 0.0
        c = np.r_[coach[:5], float(leg.toe_swing(coach[4], _TOE_LIMIT)) * (1.0 - landed)]
        inner = -coach[1] * (1.0 if side == "l" else -1.0)  # the lean toward this leg's side
        if inner > 0:
            u = min(max((leg_phase - contact) / (1.0 - contact), 0.0), 1.0)
            lift = 2 * abs(self.geom.hip[0]) * math.sin(inner) / LIFT * math.sin(math.pi * u) ** 2
            c[2:4] += [lift, -lift]  # the knee bends by twice as much as the thigh rises
        return leg.planar(side, pelvis_r, *c)

    def _swinging(self, side, leg_phase, pelvis_r, coach, landing=None):
        """A swinging leg: :meth:`_free`, eased from how the trailing foot left the floor, and toward its
        landing (the landing's values and rates at the strike, as predicted)."""
        foot = self.feet[side]
        angles = self._free(side, leg_phase, pelvis_r, coach)
        if foot.ease is not None and foot.ease.covers(leg_phase):
            angles = angles + foot.ease(leg_phase)
        begin = 1.0 - LANDING * (1.0 - self._contact())
        if leg_phase >= begin:
            values, rates = foot.landing if landing is None else landing
            zero = np.zeros(len(leg.LEG_DOFS))
            angles = angles + Ease(begin, 1.0, zero, zero, values, rates)(leg_phase)
        return angles

    def _above_floor(self, side, leg_phase, pelvis_r, pelvis_p, angles):
        """A swinging leg whose heel or toe tip would dip below the floor (by a fraction of a millimetre:
        what the plane's plan and the landing leave), lifted by its hip, knee and ankle flexion, up and
        not along the floor, by :func:`_floor_lift`: 0 where the point is well above the floor, never
        letting it below, and at rest at the toe-off and at the strike. The toe tip, which left the floor
        at toe-off, also keeps RISE times as high as it has moved along it since (up to RISE_MOST), so
        it never slides along the floor as it leaves."""
        near = min(leg_phase - self._contact(), 1.0 - leg_phase)
        reached = leg.forward(self.geom, side, pelvis_r, pelvis_p, angles)
        moved_off = float(np.linalg.norm((reached["tip"] - self.feet[side].left_from)[[0, 2]]))
        rise = {"heel": 0.0, "tip": RISE_MOST * math.tanh(RISE * moved_off / RISE_MOST)}
        out = angles.copy()
        for point in ("heel", "tip"):
            lift = _floor_lift(reached[point][1] - rise[point], near)
            if lift < 1e-9:
                continue
            jac = np.zeros((3, 3))
            for j, k in enumerate((0, 3, 4)):
                moved = angles.copy()
                moved[k] += 1e-6
                jac[:, j] = (leg.forward(self.geom, side, pelvis_r, pelvis_p, moved)[point] - reached[point]) / 1e-6
            out[[0, 3, 4]] += np.linalg.lstsq(jac, [0.0, lift, 0.0], rcond=1e-6)[0]
        return out

    # -- events -------------------------------------------------------------------------
    def _plant_initial_feet(self):
        """Footprints at phase 0: the right heel on the floor under the coach's right foot, the body
        over it, and the left toe tip where the coach's left leg, hung from there, puts it."""
        self.feet = {side: _Foot(side) for side in SIDES}
        _, pelvis_r, coach, _ = self._coach(0.0, 0.0)
        right = leg.forward(self.geom, "r", pelvis_r, np.zeros(3), leg.planar("r", pelvis_r, *coach["r"]))
        self.feet["r"].heel, self.feet["r"].yaw = right["heel"] * [1.0, 0.0, 1.0], float(coach["r"][0])
        _, _, pelvis_p, _, _ = self._pose(0.0, 0.0, place_trailing=True)
        self._reach = float(self.feet["r"].heel[2] - pelvis_p[2])  # how far ahead of the pelvis a heel strikes

    def _events(self, before, after, s_before, s_after):
        """Toe-offs and heel strikes between phases ``before`` and ``after``, in the order they happen."""
        stance_fraction = self._contact()
        found = []
        for side in SIDES:
            start = self._leg_phase(side, before)
            if self.feet[side].stance and start + after - before >= stance_fraction:
                # as the walk quickens the support shrinks: a boundary that passed the foot is now
                found.append((max(stance_fraction - start, 0.0), side, "toe-off"))
            if 0.0 < 1.0 - start <= after - before:
                found.append((1.0 - start, side, "strike"))
        for ahead, side, kind in sorted(found):
            s = s_before + (s_after - s_before) * ahead / (after - before)
            (self._toe_off if kind == "toe-off" else self._strike)(side, before + ahead, s)

    def _back(self, phase, s, step):
        """Phase and path position ``step`` of a cycle earlier."""
        return phase - step, s - self.speed * step * self.timing().cycle

    def _toe_off(self, side, phase, s):
        """The trailing foot leaves: from here its leg eases from where the IK held it back onto the coach."""
        differences = []
        for step in (_STEP, 1e-9):
            p, at = self._back(phase, s, step)
            _, pelvis_r, _, legs, _ = self._pose(p, at)
            free = self._free(side, self._leg_phase(side, phase), pelvis_r, self._coach(p, at)[2][side])
            differences.append(legs[side] - free)
        foot = self.feet[side]
        begin = self._leg_phase(side, phase - 1e-9)
        zero = np.zeros(len(leg.LEG_DOFS))
        foot.ease = Ease(begin, begin + RELEASE * (1.0 - self._contact()), differences[1],
                         (differences[1] - differences[0]) / _STEP, zero, zero)
        foot.left_from = foot.heel + leg.sole(self.geom, foot.yaw)  # where its toe tip left the floor
        foot.stance = False

    def _strike(self, side, phase, s):
        """The heel lands: it becomes the footprint and the root, and the landing's easing fades out of the leg."""
        landed = []
        for step in (_STEP, 1e-9):
            p, at = self._back(phase, s, step)
            _, pelvis_r, pelvis_p, legs, _ = self._pose(p, at)
            landed.append(leg.plane_coordinates(side, pelvis_r, legs[side]) - self._coach(p, at)[2][side])
        foot = self.feet[side]
        foot.lean = float(leg.plane_coordinates(side, pelvis_r, legs[side])[1])
        heel_x, _, heel_z, _, foot.yaw = self._foot_state(side, pelvis_r, pelvis_p, legs[side])
        foot.heel = np.array([heel_x, 0.0, heel_z])
        for d, step in zip(landed, (_STEP, 1e-9)):  # the root's pitch passes through flat_pass: ease its leg's pitch
            coach_pitch = self._coach(*self._back(phase, s, step))[2][side][4]
            d[4] = leg.flat_pass_inverse(coach_pitch + d[4], self.plan.width) - coach_pitch
        landed = [d * [0.0, 1.0, 1.0, 1.0, 1.0, 0.0] for d in landed]  # the yaw is the footprint's, the toe the roll's
        zero = np.zeros(len(PLANE))
        foot.ease = Ease(0.0, SETTLE, landed[1], (landed[1] - landed[0]) / _STEP, zero, zero)
        foot.stance = True

    def _predict_landing(self, side, phase, s):
        """Improve the landing of a swinging foot (one Newton step a frame, from the last): at its strike
        its heel is on the floor, CATCH_UP of the way (at most MOST) from where it would land to as far
        along the path as in a straight walk (so the walk keeps its speed on curves); at rest; the foot
        level across and no longer turning."""
        foot = self.feet[side]
        ahead = 1.0 - self._leg_phase(side, phase)
        strike, at = phase + ahead - 1e-9, s + self.speed * ahead * self.timing().cycle
        values, rates = foot.landing

        def state(p, at, landing=(values, rates)):
            _, pelvis_r, pelvis_p, legs, _ = self._pose(p, at, landing=landing)
            return pelvis_r, pelvis_p, legs[side]

        pelvis_r, pelvis_p, angles = state(strike, at)
        now = self._foot_state(side, pelvis_r, pelvis_p, angles)
        jac = np.zeros((5, len(leg.LEG_DOFS)))
        for k in LANDED:
            moved = angles.copy()
            moved[k] += 1e-6
            jac[:, k] = _turned(self._foot_state(side, pelvis_r, pelvis_p, moved) - now) / 1e-6
        velocity = _turned(now - self._foot_state(side, *state(*self._back(strike, at, _STEP)))) / _STEP
        ground, heading = self.path.at(at + self._reach)  # the footprint, as far along as in a straight walk
        floor = np.array([[math.sin(heading), 0.0, math.cos(heading)], [math.cos(heading), 0.0, -math.sin(heading)]])
        natural = floor @ self._foot_state(side, *state(strike, at, np.zeros_like(foot.landing)))[:3]
        lead = floor[0] @ [ground[0], 0.0, ground[1]] - natural[0]
        goal = natural + [float(np.clip(CATCH_UP * lead, -MOST, MOST)), 0.0]  # along, not across
        place = np.vstack([jac[[1, 3]], floor @ jac[:3]])
        values = values - _limited(np.linalg.lstsq(place, np.r_[now[[1, 3]], floor @ now[:3] - goal], rcond=1e-9)[0])
        rates = rates - _limited(np.linalg.lstsq(jac, velocity, rcond=None)[0], 10 * MAX_STEP)
        landing = np.array([np.clip(v, -most, most) for v, most in zip((values, rates), MAX_LANDING)])
        change = float(np.abs(landing - foot.landing).max())
        foot.landing = landing
        return change

    def _foot_state(self, side, pelvis_r, pelvis_p, angles):
        """The heel's place, the foot's roll across (its x axis's height) and its yaw."""
        reached = leg.forward(self.geom, side, pelvis_r, pelvis_p, angles)
        return np.r_[reached["heel"], reached["foot"][1, 0], leg.yaw_pitch(reached["foot"])[0]]

    # -- stepping ------------------------------------------------------------------------
    def step(self, t, dt, inputs):
        before, s_before = self.phase, self.s
        if dt > 0:
            self._ease(dt)
            self.phase += dt / self.timing().cycle
            self.s += self.speed * dt
        if self.values["feet"] == "model":
            return self._model_pose()
        self._events(before, self.phase, s_before, self.s)
        begin = 1.0 - LANDING * (1.0 - self._contact())
        for side in SIDES:
            if not self.feet[side].stance and self._leg_phase(side, self.phase) >= begin:
                for _ in range(NEWTON_STEPS):
                    if self._predict_landing(side, self.phase, self.s) < 1e-6:
                        break
        return self._pose(self.phase, self.s)[0]


def _within_reach(distance):
    """A hip-to-ankle ``distance`` (of the leg's reach) eased onto a bound short of the reach: the same up
    to REACH_EASE, then a tanh that meets REACH_MOST smoothly and never passes it."""
    if distance <= REACH_EASE:
        return distance
    span = REACH_MOST - REACH_EASE
    return REACH_EASE + span * math.tanh((distance - REACH_EASE) / span)


def _floor_lift(y, near):
    """How far to raise a swinging foot's point at height ``y``, ``near`` (of the cycle) from its toe-off
    or its strike: a softplus of the margin it lacks, w log(1 + exp((m - y) / w)), which is at least
    that margin (so the point stays at least m above the floor) and vanishes well above it; the
    margin m and the softness w grow from 0 at the events as tanh(near / FLOOR_EASE)^2, so the lift
    is 0 there with a rate of 0."""
    scale = math.tanh(max(near, 0.0) / FLOOR_EASE) ** 2
    if scale <= 0:
        return 0.0
    softness = FLOOR_SOFTNESS * scale
    return float(leg.softplus(FLOOR_MARGIN * scale - y, softness))


def _limited(step, most=None):
    """A Newton step no longer than ``most`` (MAX_STEP), so a landing out of reach settles, never runs away."""
    most = MAX_STEP if most is None else most
    return step * min(1.0, most / max(float(np.linalg.norm(step)), 1e-12))


def _turned(change):
    """A change of the foot's state (:meth:`Walking._foot_state`), its yaw's taken the short way round."""
    change[4] = (change[4] + math.pi) % (2 * math.pi) - math.pi
    return change


@hookimpl
def trackcore_generators():
    return [Walking]
