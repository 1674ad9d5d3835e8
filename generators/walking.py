"""The walking generator: the global walking model on the built-in humanoid, with planted feet.

The model (:mod:`generators.walking_model`) gives every joint curve as a function of the
cycle phase and the normalized velocity RV. This generator advances the phase by
``dt / Dc`` (never from absolute time, so speed changes are smooth), moves the pelvis along
a path at the speed V, and keeps each stance foot planted with a closed-form leg IK
(:mod:`generators.walking_leg`):

- a stance foot rolls on its footprint: about the heel while the model's foot pitch is
  toe-up, then about the ball with the toes flat; its yaw stays that of the footprint; it
  rolls further onto its toes when the leg cannot reach it, puts its heel down first when
  the leg would have to bend more than the model's knee;
- the pelvis height is the one at which the stance leg reaches its foot with the model's
  knee flexion, so in single support the stance knee follows the model (in double support
  the preference passes from the trailing leg to the leading one);
- a swing foot follows the model's foot, eased from where it left the floor, kept a little
  above the floor, and down onto it at heel strike; before that the pelvis eases down (at
  most MAX_DROP) to where the leg, as straight as at heel strike, reaches the model's
  footprint, and the foot lands nearer if it still cannot.

docs/generators.md has the measured slip, penetration, timing and deviations.
"""

import math

import numpy as np

from . import walking_leg as leg
from . import walking_model as model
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
CLEARANCE = 0.02  # of Ht: how high a swinging foot stays above the floor at mid-swing (ours)
LIFT_OFF = 0.003  # m: a foot leaving the floor rises at least as far as it moves along, up to this (ours)
MAX_ROLL = math.radians(60)  # the furthest a foot rolls onto its toes (the toe's limit)
ROLL_RATE = math.radians(300)  # per second: how fast a roll may leave the model's (ours)
ROLL_STEPS = 24  # samples searched for the roll nearest the model's (then bisected)
LANDING = 0.3  # the swing progress from which the pelvis eases down for the heel strike (ours)
MAX_DROP = 0.03  # of Ht: how far it goes down at most; further, the foot lands nearer (ours)
TOUCH_DOWN = 0.7  # the swing progress from which the heel heads for the floor (ours)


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
              help="planted: stance feet held by leg IK; model: the model's joint curves as they are"),
        Param("smoothing", float, 0.3, low=0, high=5, unit="s",
              help="time constant with which speed and personification changes take effect"),
        *gains, *offsets)


def _smoothstep(u):
    u = min(max(u, 0.0), 1.0)
    return u * u * (3 - 2 * u)


class _Leg:
    """Where one foot is: its footprint while in stance, what it left behind when in swing."""

    def __init__(self, angles, foot):
        self.stance = True
        self.last = angles  # the leg's angles in the last frame
        self.ankle_world, self.heel_world, self.model_ankle = foot["ankle"], foot["heel"], foot["ankle"]
        self.model_yaw, _ = leg.yaw_pitch(foot["foot"])
        self.yaw = self.model_yaw  # the footprint's yaw
        self.heel = foot["heel"] * [1.0, 0.0, 1.0]  # the footprint of the heel, on the floor
        self.lift_offset = np.zeros(3)  # the ankle's offset from the model's when it left the floor
        self.lift_point = self.ankle_world  # and where it was then
        self.yaw_offset = 0.0
        self.model_pitch = self.pitch = leg.yaw_pitch(foot["foot"])[1]
        self.pitch_offset = 0.0
        self.roll_change = 0.0  # how much further than the model's the foot has rolled
        self.toe_at_lift = 0.0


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
        self._memo = {}
        self.phase, self.s = 0.0, 0.0
        self.legs = self._plant_initial_feet()

    def set(self, **params):
        """Change parameters while walking; a new ``rv`` replaces a ``speed`` given before."""
        changes = self.params.changes(params)
        if "path" in changes or "curves" in changes:
            raise ParameterError("walking: the path and the curves cannot change while walking; reset instead")
        if "rv" in changes and "speed" not in changes:
            changes["speed"] = None
        self._targets({**self.values, **changes})
        self.values.update(changes)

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
        eased = {k: self.current[k] + (v - self.current[k]) * weight for k, v in targets.items()}
        if eased != self.current:
            self.current, self._memo = eased, {}

    # -- the model pose ----------------------------------------------------------------
    @property
    def rv(self):
        return self.current["rv"]

    @property
    def speed(self):
        return self.current["rv"] * self.ht

    def timing(self):
        return model.timing(self.current["rv"], self.current["step_length"])

    def _curves(self, phase):
        """Personified trajectories at the reference leg's ``phase`` (degrees, fractions of Ht)."""
        c = self.current
        raw = model.trajectories(c["rv"], phase, c["step_length"])
        if self.measured is not None:
            raw = self.measured.replace(raw, c["rv"], phase)
        return {name: float(raw[name]) * c[f"{name}_gain"] + c.get(f"{name}_offset", 0.0) for name in raw}

    def _lean(self, s):
        """How far the body leans into the turn at ``s``: atan(V^2 / (g R)), when ``lean`` is on."""
        if not self.values["lean"]:
            return 0.0
        return math.atan(self.speed ** 2 * self.path.curvature(s) / GRAVITY)

    def _model_values(self, phase, ground, heading, lean=0.0):
        """DOF values of the model pose (pelvis from the path, leaning ``lean`` rad into a left turn)
        at ``phase``; returns (values, right, left)."""
        right, left = self._curves(phase), self._curves(phase + 0.5)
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
        for side, curves, other in (("r", right, left), ("l", left, right)):
            values[col[f"{side}_hip.flexion"]] = math.radians(curves["hip"])
            values[col[f"{side}_knee.flexion"]] = math.radians(curves["knee"])
            values[col[f"{side}_ankle.flexion"]] = math.radians(curves["ankle"])
            values[col[f"{side}_shoulder.flexion"]] = math.radians(curves["shoulder"])
            values[col[f"{side}_elbow.flexion"]] = math.radians(curves["elbow"])
        return values, right, left

    def _pelvis_frame(self, values, height):
        """World rotation and position of the pelvis frame the hips hang from."""
        col = self.columns
        rotation = (leg.ry(values[col["pelvis.torsion"]]) @ leg.rx(values[col["pelvis.tilt"]])
                    @ leg.rz(values[col["pelvis.list"]]))
        position = self.pelvis_rest + [values[col["pelvis.tx"]], 0.0, values[col["pelvis.tz"]]]
        position[1] = height
        return rotation, position

    def _leg_angles(self, values, side):
        return np.array([values[self.columns[f"{side}_{name}"]] for name in leg.LEG_DOFS])

    # -- feet ----------------------------------------------------------------------------
    def _stance_target(self, state, pitch):
        """Ankle position and foot rotation of a planted foot rolling at ``pitch`` (toe-up > 0)."""
        g = self.geom
        if pitch >= 0:
            foot = leg.foot_rotation(state.yaw, pitch)
            return state.heel - foot @ g.heel, foot, 0.0
        flat = leg.foot_rotation(state.yaw, 0.0)
        ball = state.heel + flat @ (g.ball - g.heel)
        foot = leg.foot_rotation(state.yaw, pitch)
        return ball - foot @ g.ball, foot, pitch

    def _plant_initial_feet(self):
        """Footprints under the model's feet at phase 0, the lower foot on the floor."""
        ground, heading = self.path.start()
        values, _, _ = self._model_values(self.phase, ground, heading, self._lean(0.0))
        pelvis_r, origin = self._pelvis_frame(values, 0.0)
        feet = {side: leg.forward(self.geom, side, pelvis_r, origin, self._leg_angles(values, side))
                for side in SIDES}
        lift = np.array([0.0, -min(min(f["heel"][1], f["tip"][1]) for f in feet.values()), 0.0])
        legs = {}
        for side, foot in feet.items():
            foot = {k: (v + lift if k != "foot" else v) for k, v in foot.items()}
            state = legs[side] = _Leg(self._leg_angles(values, side), foot)
            if leg.yaw_pitch(foot["foot"])[1] < 0:
                flat = leg.foot_rotation(state.yaw, 0.0)
                ball = foot["ball"] * [1.0, 0.0, 1.0] + [0.0, (flat @ (self.geom.ball - self.geom.heel))[1], 0.0]
                state.heel = (ball - flat @ (self.geom.ball - self.geom.heel)) * [1.0, 0.0, 1.0]
        return legs

    def _leg_length(self, curve):
        """Hip-to-ankle distance of a leg bent at the model's knee flexion."""
        g, knee = self.geom, math.radians(curve["knee"])
        return math.sqrt(g.thigh ** 2 + g.shank ** 2 + 2 * g.thigh * g.shank * math.cos(knee))

    def _hip(self, side, pelvis_r, origin):
        """World position of a hip joint."""
        return origin + pelvis_r @ ((leg.MIRROR if side == "r" else np.eye(3)) @ self.geom.hip)

    def _reach(self, side, pelvis_r, origin, ankle, length):
        """The pelvis height at which a leg of ``length`` just reaches ``ankle`` (``origin``: the pelvis at height 0)."""
        hip = self._hip(side, pelvis_r, origin)
        across = (hip[0] - ankle[0]) ** 2 + (hip[2] - ankle[2]) ** 2
        return ankle[1] - hip[1] + math.sqrt(max(length ** 2 - across, 0.0))

    def _height(self, pelvis_r, origin, curves, planted, leading, blend):
        """The pelvis height: where the stance leg's knee is the model's, within the stance legs' reach.

        In double support the preference passes from the trailing leg to the ``leading`` one
        (``blend`` from 0 to 1). The leading leg caps the height at the reach of the leg as
        straight as at heel strike; the trailing foot rolls further onto its toes when it must
        (:meth:`_roll`), so it caps the height only at its furthest roll, MAX_ROLL, and less and
        less over the last part of the double support, letting it go just before its toe-off.
        """
        preferred = {side: self._reach(side, pelvis_r, origin, target[0], self._leg_length(curves[side]))
                     for side, target in planted.items()}
        if len(preferred) == 2:
            trailing = "l" if leading == "r" else "r"
            height = (1 - blend) * preferred[trailing] + blend * preferred[leading]
        else:
            leading = next(iter(preferred))
            height = preferred[leading]
        straight = self._strike_length()
        caps = [self._reach(leading, pelvis_r, origin, planted[leading][0], straight)]
        if len(planted) == 2:
            rolled = self._stance_target(self.legs[trailing], -MAX_ROLL)[0]
            holding = 1.0 - _smoothstep((blend - 0.4) / 0.6)
            slack = self.ht * (1.0 - holding) / max(holding, 1e-6)
            caps.append(self._reach(trailing, pelvis_r, origin, rolled, straight) + slack)
        return min([height] + caps)

    def _remembered(self, key, compute):
        """A value that depends only on the current parameters, computed once until they change."""
        if key not in self._memo:
            self._memo[key] = compute()
        return self._memo[key]

    def _strike_length(self):
        """Hip-to-ankle distance of the leg at heel strike (the model's knee there)."""
        return self._remembered("strike length", lambda: self._leg_length(self._curves(0.0)))

    def _stance_shift(self):
        """See :meth:`_compute_stance_shift` (remembered until the parameters change)."""
        return self._remembered("stance shift", self._compute_stance_shift)

    def _compute_stance_shift(self):
        """How far back of the model's footprint a foot lands (m), centring its stance on the model's.

        The model's legs sweep further in a stance than the pelvis travels at the timing
        laws' speed; landing half the difference nearer makes the planted foot as far from
        the model's at heel strike as at toe-off.
        """
        timing = self.timing()
        strike_values, _, _ = self._model_values(0.0, np.zeros(2), 0.0)
        lift_values, _, _ = self._model_values(timing.stance_fraction, np.zeros(2), 0.0)
        feet = []
        for values in (strike_values, lift_values):
            pelvis_r, origin = self._pelvis_frame(values, 0.0)
            foot = leg.forward(self.geom, "r", pelvis_r, origin, self._leg_angles(values, "r"))
            feet.append(foot)
        flat_ball = feet[0]["heel"][2] + (self.geom.ball - self.geom.heel)[2]
        planted_at_lift = flat_ball - self.speed * timing.support
        return max(0.0, 0.5 * (planted_at_lift - feet[1]["ball"][2]))

    def _landing_height(self, side, leg_phase):
        """The pelvis height at this leg's coming heel strike that lets the leg reach the model's footprint.

        The pose at the strike is predicted from the path, the speed and the model's curves.
        """
        ahead = (1.0 - leg_phase) * self.timing().cycle
        ground, heading = self.path.at(self.s + self.speed * ahead)
        values, _, _ = self._model_values(self.phase + (1.0 - leg_phase), ground, heading,
                                          self._lean(self.s + self.speed * ahead))
        pelvis_r, origin = self._pelvis_frame(values, 0.0)
        foot = leg.forward(self.geom, side, pelvis_r, origin, self._leg_angles(values, side))
        ankle = foot["ankle"] - [0.0, foot["heel"][1], 0.0]
        ankle = ankle - self._stance_shift() * np.array([np.sin(heading), 0.0, np.cos(heading)])
        landing = self._reach(side, pelvis_r, origin, ankle, self._strike_length())
        return landing

    def _within_reach(self, side, pelvis_r, pelvis_p, ankle):
        """A swinging foot the leg, as straight as at heel strike, cannot reach comes nearer, level."""
        hip = self._hip(side, pelvis_r, pelvis_p)
        length = self._strike_length()
        reach = ankle - hip
        if np.linalg.norm(reach) <= length:
            return ankle
        across = np.array([reach[0], 0.0, reach[2]])
        room = math.sqrt(max(length ** 2 - reach[1] ** 2, 0.0))
        return hip + [0.0, reach[1], 0.0] + across * (room / max(np.linalg.norm(across), 1e-9))

    def _roll(self, state, side, pelvis_r, pelvis_p, target, pitch, knee, dt):
        """Adjust how far a foot on its toes has rolled so its leg reaches it with the model's knee.

        Too far for the leg even straight: the foot rolls further onto its toes (push-off).
        Nearer than the model's knee allows: the heel comes down first (down to a flat
        foot), before the knee bends more than the model's. The roll nearest the model's
        that does it is taken, and the difference from the model's roll changes at ROLL_RATE
        at most, except to reach (the reach hardly changes over a wide range of rolls, where
        the nearest one may jump).
        """
        if target[2] == 0.0:
            return target
        hip = self._hip(side, pelvis_r, pelvis_p)
        straight = self.geom.reach * math.cos(math.radians(1.0))
        bent = self._leg_length({"knee": math.degrees(knee)})
        distance = np.linalg.norm(target[0] - hip)
        if distance > straight:
            roll = self._nearest_roll(state, hip, pitch, min(-MAX_ROLL, pitch), straight)
        elif distance < bent:
            roll = self._nearest_roll(state, hip, pitch, 0.0, bent)
        else:
            roll = pitch
        change = roll - pitch
        if dt > 0:
            limit = ROLL_RATE * dt
            change = max(change, state.roll_change - limit) if distance > straight else \
                float(np.clip(change, state.roll_change - limit, state.roll_change + limit))
        state.roll_change = change
        return self._stance_target(state, min(pitch + change, 0.0)) if change else target

    def _nearest_roll(self, state, hip, start, end, goal):
        """The roll from ``start`` toward ``end`` nearest ``start`` at which the ankle is ``goal`` from the hip."""
        def miss(roll):
            return np.linalg.norm(self._stance_target(state, roll)[0] - hip) - goal

        rolls = np.linspace(start, end, ROLL_STEPS + 1)
        before = miss(start)
        for low, high in zip(rolls[:-1], rolls[1:]):
            after = miss(high)
            if (after > 0) != (before > 0):
                for _ in range(20):
                    middle = 0.5 * (low + high)
                    if (miss(middle) > 0) == (before > 0):
                        low = middle
                    else:
                        high = middle
                return 0.5 * (low + high)
            before = after
        return end

    def _events(self, state, side, stance):
        """Heel strike: plant the footprint where the heel is; toe-off: remember how far off the model it was."""
        if stance and not state.stance:
            state.heel = state.heel_world * [1.0, 0.0, 1.0]
            state.roll_change = 0.0
            state.yaw = state.model_yaw
        elif state.stance and not stance:
            state.lift_offset = state.ankle_world - state.model_ankle
            state.lift_point = state.ankle_world
            state.yaw_offset = state.yaw - state.model_yaw
            state.pitch_offset = state.pitch - state.model_pitch
            state.toe_at_lift = state.last[-1]
        state.stance = stance

    def _swing_target(self, state, model_foot, progress):
        """Ankle and foot of a swinging foot at pelvis height 0, and how much of the height it follows.

        The model's foot, eased off where it left the floor and, from TOUCH_DOWN on, down
        onto the floor (its heel height scaled to zero at heel strike).
        """
        leave = 1.0 - _smoothstep(progress / 0.5)
        land = _smoothstep((progress - TOUCH_DOWN) / (1.0 - TOUCH_DOWN))
        yaw, pitch = leg.yaw_pitch(model_foot["foot"])
        foot = leg.foot_rotation(yaw + state.yaw_offset * leave, pitch + state.pitch_offset * leave)
        yaw_now = self.path.at(self.s)[1]
        back = self._stance_shift() * land * np.array([np.sin(yaw_now), 0.0, np.cos(yaw_now)])
        ankle = model_foot["ankle"] + state.lift_offset * leave - back
        heel = ankle + foot @ self.geom.heel
        return ankle - [0.0, heel[1] * land, 0.0], foot, state.toe_at_lift * leave, 1.0 - land

    def _above_floor(self, ankle, foot, toe, progress, lift_point):
        """Raise a swinging foot to keep its heel and toe tip a little above the floor: from the
        toe-off on it goes up at once, at least as far as it has moved along the floor from
        ``lift_point`` until LIFT_OFF (so the toes neither scuff nor slide), and comes down smoothly."""
        g = self.geom
        heel_y = (ankle + foot @ g.heel)[1]
        tip_y = (ankle + foot @ (g.ball + leg.rx(toe) @ g.tip))[1]
        arch = math.sin(math.pi * min(max(progress, 0.0), 1.0))
        clearance = CLEARANCE * self.ht * (math.sqrt(arch) if progress < 0.5 else arch)
        if progress < 0.5:
            clearance = max(clearance, min(float(np.linalg.norm((ankle - lift_point)[[0, 2]])), LIFT_OFF))
        return ankle + [0.0, max(0.0, clearance - min(heel_y, tip_y)), 0.0]

    # -- stepping ------------------------------------------------------------------------
    def step(self, t, dt, inputs):
        if dt > 0:
            self._ease(dt)
            self.phase += dt / self.timing().cycle
            self.s += self.speed * dt
        if self.values["feet"] == "model":
            return self._model_pose()
        stance_fraction = self.timing().stance_fraction
        ground, heading = self.path.at(self.s)
        values, right, left = self._model_values(self.phase, ground, heading, self._lean(self.s))
        curves = {"r": right, "l": left}
        pelvis_r, origin = self._pelvis_frame(values, 0.0)
        planted, swinging, pitches = {}, {}, {}
        for side, state in self.legs.items():
            leg_phase = (self.phase + _PHASE_OF[side]) % 1.0
            model_foot = leg.forward(self.geom, side, pelvis_r, origin, self._leg_angles(values, side))
            state.model_yaw, state.model_pitch = leg.yaw_pitch(model_foot["foot"])
            pitch = state.model_pitch
            self._events(state, side, leg_phase < stance_fraction)
            pitches[side] = pitch
            if state.stance:
                planted[side] = self._stance_target(state, pitch)
            else:
                progress = (leg_phase - stance_fraction) / (1.0 - stance_fraction)
                swinging[side] = (progress, model_foot["ankle"], self._swing_target(state, model_foot, progress))
        phases = {side: (self.phase + _PHASE_OF[side]) % 1.0 for side in planted}
        leading = min(phases, key=phases.get) if phases else None
        overlap = max(stance_fraction - 0.5, 1e-6)
        blend = _smoothstep(phases[leading] / overlap) if leading else 0.0
        height = self._height(pelvis_r, origin, curves, planted, leading, blend)
        for side, (progress, _, _) in swinging.items():
            lower = _smoothstep((progress - LANDING) / (1.0 - LANDING))
            leg_phase = (self.phase + _PHASE_OF[side]) % 1.0
            height -= lower * min(MAX_DROP * self.ht, max(0.0, height - self._landing_height(side, leg_phase)))
        pelvis_p = origin + [0.0, height, 0.0]
        planted = {side: self._roll(self.legs[side], side, pelvis_r, pelvis_p, target, pitches[side],
                                    math.radians(curves[side]["knee"]), dt)
                   for side, target in planted.items()}
        values[self.columns["pelvis.ty"]] = height - self.pelvis_rest[1]
        for side, state in self.legs.items():
            if state.stance:
                ankle, foot, toe = planted[side]
            else:
                progress, model_ankle, (ankle, foot, toe, follows) = swinging[side]
                ankle = self._above_floor(ankle + [0.0, height * follows, 0.0], foot, toe, progress, state.lift_point)
                ankle = self._within_reach(side, pelvis_r, pelvis_p, ankle)
                state.model_ankle = model_ankle + [0.0, height, 0.0]
            angles, _ = leg.inverse(self.geom, side, pelvis_r, pelvis_p, ankle, foot, toe)
            for name, value in zip(leg.LEG_DOFS, angles):
                values[self.columns[f"{side}_{name}"]] = value
            reached = leg.forward(self.geom, side, pelvis_r, pelvis_p, angles)
            state.ankle_world, state.heel_world, state.last = reached["ankle"], reached["heel"], angles
            state.pitch = leg.yaw_pitch(reached["foot"])[1]
            if state.stance:
                state.model_ankle = self._model_ankle(side, pelvis_r, pelvis_p, curves[side])
        return values

    def _model_pose(self):
        """The model as it is: its curves, the pelvis at Tv above the height where the heel strikes the floor."""
        ground, heading = self.path.at(self.s)
        values, right, _ = self._model_values(self.phase, ground, heading, self._lean(self.s))
        strike, strike_curves, _ = self._model_values(0.0, np.zeros(2), 0.0)
        pelvis_r, origin = self._pelvis_frame(strike, 0.0)
        heel = leg.forward(self.geom, "r", pelvis_r, origin, self._leg_angles(strike, "r"))["heel"]
        base = -heel[1] - strike_curves["vertical"] * self.ht
        values[self.columns["pelvis.ty"]] = base + right["vertical"] * self.ht - self.pelvis_rest[1]
        return values

    def _model_ankle(self, side, pelvis_r, pelvis_p, curve):
        model_angles = np.zeros(len(leg.LEG_DOFS))
        model_angles[[0, 3, 4]] = np.radians([curve["hip"], curve["knee"], curve["ankle"]])
        return leg.forward(self.geom, side, pelvis_r, pelvis_p, model_angles)["ankle"]


@hookimpl
def trackcore_generators():
    return [Walking]
