"""Coach-Trainee correction: a duplicate of the figure (the trainee) tracks a reference motion
(the coach) through the secondary task of IK, while half-space constraints on end
effectors are the main task (Boulic & Thalmann 1992).

Each effector is asked, at each frame and for each constraint, for a lift: how far its
distance to the boundary must exceed the coach's. The lift puts the effector at
(1 - f) x + f W, x its coach's distance, f the transition of the zone of thickness W
(:mod:`trackcore.constraints`), from the current frame alone (the paper's online method).
The main task has one row per effector and constraint asking for its lift, along the
boundary normal. The step

    dtheta = J+ (goal - now) + (I - J+ J)(-deviation)

is taken from the coach's posture plus the last frame's deviation: the main task by damped
least squares, the secondary task (back onto the coach) in its null space with the exact
projector; a few Newton rounds then remove the linearization's remainder of the main task.
While one effector of a chain is lifted, the others keep their distance along their nearest
boundary (rows with zero residual), so rows never appear or vanish during a correction.
Where no effector of a chain is lifted, its deviation from the coach is 0: the trainee is
the coach. ``max_step`` bounds how much the deviation changes in a frame: when a constraint
vanishes far from the coach, the trainee tracks back to it at that rate, and any penetration
left is pushed back onto the boundary.

With a ``lookahead`` the correction anticipates (offline, the coach's future known): each lift
is eased in time, and over each span of lifted frames the joints take the smoothest change that
keeps every effector at least at its lift (:mod:`trackcore.anticipation`).
"""

from dataclasses import dataclass, field

import numpy as np

from trackcore.anticipation import eased_lift, smoothest, switching_speed
from trackcore.constraints import transition
from trackcore.errors import EditError, HierarchyError, ParameterError
from trackcore.ik import Damping, clip_norm, limited_step
from trackcore.jacobian import Chain
from trackcore.kinematics import forward_transforms, positions
from trackcore.sequence import Sequence, check_rate, dof_values

_SETTLE_ROUNDS = 8  # at most, for the first frame of a correction to reach the step's fixed point


@dataclass
class Correction:
    """A correction's frames: the coach and trainee values (F, C) of the ``dofs`` corrected
    (``rotational`` (C,) marks angles), each effector's lift (F, E) (the largest over the
    constraints: how much farther from its boundary than its coach it was asked to be), its
    signed distance to the nearest boundary (F, E) and world position (F, E, 3) for the coach
    and the trainee, and the recorded trainee ``sequence``. ``chains`` maps each chain's root
    to its effectors, ``columns`` to the columns of ``dofs`` it drives; ``transition`` (F, E)
    marks where an effector is on its way between free and on a boundary (lifted, yet above it)."""

    times: np.ndarray
    dofs: list
    effectors: list
    coach: np.ndarray
    trainee: np.ndarray
    lift: np.ndarray
    coach_distance: np.ndarray
    trainee_distance: np.ndarray
    sequence: Sequence
    rotational: np.ndarray
    chains: dict = field(default_factory=dict)
    tolerance: float = 0.0
    columns: dict = field(default_factory=dict)
    transition: np.ndarray = None
    coach_points: np.ndarray = None
    trainee_points: np.ndarray = None
    lookahead: float = 0.0

    def summary(self, length_unit="units"):
        """Before (the coach) and after (the trainee): violating frames, deepest penetration, and
        the largest deviation from the coach of an angle (radians, modulo a turn) and of a length;
        lengths are in the figure's unit, named ``length_unit`` in the keys (``deepest_penetration_m``)."""
        deviation = deviations(self.trainee, self.coach, self.rotational)
        return {"before": self._figures(self.coach_distance, np.zeros_like(deviation), length_unit),
                "after": self._figures(self.trainee_distance, deviation, length_unit)}

    def _figures(self, distance, deviation, unit):
        out = {"violating_frames": int((distance < -self.tolerance).any(axis=1).sum()),
               f"deepest_penetration_{unit}": float(max(0.0, -distance.min())) if distance.size else 0.0}
        for kind, columns, suffix in (("angle", self.rotational, "rad"), ("length", ~self.rotational, unit)):
            part = deviation[:, columns]
            largest = float(part.max()) if part.size else 0.0
            names = np.asarray(self.dofs)[columns]
            out[f"largest_{kind}_deviation_{suffix}"] = largest
            out[f"largest_{kind}_deviation_dof"] = str(names[np.argmax(part.max(axis=0))]) if largest > 0 else None
        return out


def deviations(values, reference, rotational):
    """|values - reference| (F, C), angles (``rotational`` columns) taken modulo a turn."""
    difference = np.asarray(values, dtype=float) - reference
    turned = np.abs(np.remainder(difference + np.pi, 2 * np.pi) - np.pi)
    return np.where(rotational, turned, np.abs(difference))


def correct(sequence, hierarchy, constraints, effectors, chains=None, **options):
    """The trainee's motion (values and velocities) as a new Sequence; see :func:`coach_trainee`."""
    return coach_trainee(sequence, hierarchy, constraints, effectors, chains, **options).sequence


def coach_trainee(sequence, hierarchy, constraints, effectors, chains=None, *, rate=None, lookahead=0.0,
                  max_step=0.25, tolerance=None, damping=Damping()):
    """Correct ``sequence`` (the coach) on ``hierarchy`` so ``effectors`` respect ``constraints``.

    ``chains`` names the root node of each IK chain (default: for each effector, the
    joint just below the figure's root joint, e.g. the hip); every effector is moved by
    the chain whose root is its nearest listed ancestor. ``rate`` resamples the coach
    (default: its own frames). ``lookahead`` (seconds; default 0, online: each frame from
    itself alone) makes the correction anticipate, knowing the coach's future: lifts start up to
    that long before an effector reaches a zone and the joints' change is smoothed over that time
    scale (:mod:`trackcore.anticipation`). ``max_step`` bounds the joint-space norm of each
    frame's change of the deviation from the coach (online); ``tolerance`` is the penetration left
    after a frame's correction (default: 1e-5 of the chain's length). Joints stay within their
    limits, widened at each frame to include the coach's own value.
    """
    h = hierarchy
    constraints = list(constraints)
    effectors = [h.nodes[h.index(e)].name for e in effectors]
    if not constraints or not effectors:
        raise EditError("a correction needs at least one constraint and one effector")
    if not max_step > 0:
        raise ParameterError(f"max_step must be positive, not {max_step}")
    if rate is not None:
        check_rate(rate)
    if not (lookahead >= 0 and np.isfinite(lookahead)):
        raise ParameterError(f"lookahead must be a number of seconds >= 0, not {lookahead}")
    times = sequence.frame_times(rate)
    if times.size == 0:
        raise EditError("the sequence has no frames to correct")
    frame = float(np.diff(times).max()) if times.size > 1 else 0.0
    if 0 < lookahead < frame:
        raise ParameterError(f"lookahead {lookahead:g} s is shorter than a frame: give 0 (online) or at least "
                             f"{frame:g} s")
    driven = [name for name in h.dofs if name in sequence.channels]
    coach = dof_values(h, sequence, times)
    built = _chains(h, effectors, chains, set(driven))
    world_r, world_t = forward_transforms(h, coach)
    trainee = coach.copy()
    lift = np.zeros((times.size, len(effectors)))
    passing = np.zeros((times.size, len(effectors)), dtype=bool)
    for chain in built:
        columns = [effectors.index(h.nodes[e].name) for e in chain.effectors]
        trainee[:, chain.dofs], lift[:, columns], passing[:, columns] = _track(
            chain, times, coach, chain.base_transforms(world_r, world_t), world_t[:, chain.effectors], constraints,
            lookahead, max_step, tolerance, damping)
    corrected = sorted(int(d) for chain in built for d in chain.dofs)
    described = {"constraints": [c.describe() for c in constraints], "effectors": effectors, "lookahead_s": lookahead,
                 "chains": {h.nodes[c.root].name: [h.nodes[e].name for e in c.effectors] for c in built}}
    sequence_out = _record(sequence, times, trainee, [h.dofs[d] for d in corrected], corrected, rate,
                           {**sequence.meta, "correction": described})
    coach_points, trainee_points = positions(h, coach, effectors), positions(h, trainee, effectors)
    return Correction(
        times, [h.dofs[d] for d in corrected], effectors, coach[:, corrected], trainee[:, corrected], lift,
        nearest_distance(coach_points, constraints), nearest_distance(trainee_points, constraints), sequence_out,
        h.rotational[corrected], sequence_out.meta["correction"]["chains"],
        tolerance if tolerance is not None else _tolerance(built[0]),
        {h.nodes[c.root].name: [corrected.index(int(d)) for d in c.dofs] for c in built}, passing,
        coach_points, trainee_points, lookahead)


def _record(sequence, times, trainee, names, columns, rate, meta):
    """The input's tracks sampled at ``times``, the corrected DOFs replaced by the trainee's values and velocities."""
    all_names = sequence.names
    values = sequence.sample(times, all_names)
    velocities = sequence.sample(times, all_names, derivative=True)
    recorded = np.gradient(trainee, times, axis=0) if times.size > 1 else np.zeros_like(trainee)
    where = {name: j for j, name in enumerate(all_names)}
    for name, column in zip(names, columns):
        values[:, where[name]] = trainee[:, column]
        velocities[:, where[name]] = recorded[:, column]
    return Sequence.from_frames(times, all_names, values, velocities, rate=rate or sequence.rate, meta=meta)


def nearest_distance(points, constraints):
    """The smallest signed distance (...,) of ``points`` (..., 3) to any of ``constraints``."""
    return np.min([c.distance(points) for c in constraints], axis=0)


def _chains(h, effectors, roots, driven):
    """One Chain per root, moving the effectors below it; chains must not share or nest joints."""
    if roots is None:
        owners = [_default_root(h, h.index(e)) for e in effectors]
    else:
        listed = [h.index(r) for r in roots]
        owners = [_nearest_listed(h, h.index(e), listed) for e in effectors]
    groups = {}
    for root, name in zip(owners, effectors):
        groups.setdefault(root, []).append(name)
    chains = [Chain(h, root, members) for root, members in groups.items()]
    owned = {int(d): c.root for c in chains for d in c.dofs}
    for chain in chains:
        missing = [h.dofs[d] for d in chain.dofs if h.dofs[d] not in driven]
        if missing:
            raise EditError(f"chain {h.nodes[chain.root].name!r}: the sequence has no track for {', '.join(missing)}")
        node = chain.base
        while node >= 0:
            dof = int(h.dof_of_node[node])
            if dof in owned:
                raise HierarchyError(f"chain {h.nodes[chain.root].name!r} hangs below chain "
                                     f"{h.nodes[owned[dof]].name!r}; choose chains side by side")
            node = int(h.parent[node])
    return chains


def _nearest_listed(h, node, listed):
    start = node
    while node >= 0:
        if node in listed:
            return node
        node = int(h.parent[node])
    raise HierarchyError(f"effector {h.nodes[start].name!r} is below none of the chains "
                         f"{', '.join(h.nodes[c].name for c in listed)}")


def _default_root(h, node):
    """The joint just below the figure's root joint on the way up from ``node`` (a hip, a shoulder)."""
    path = []
    while node >= 0:
        path.append(node)
        node = int(h.parent[node])
    top = {g.nodes[0] for g in h.groups}
    starts = [n for n in reversed(path) if n in top]
    if len(starts) < 2:
        raise HierarchyError(f"cannot choose a chain for {h.nodes[path[0]].name!r}: name one with chains")
    return starts[1]


def _tolerance(chain):
    """The default penetration left after a correction: 1e-5 of the chain's length."""
    return 1e-5 * float(np.linalg.norm(chain.offset, axis=1).sum())


def lifts(coach_distance, constraints, times=None, lookahead=0.0):
    """How much farther from each boundary than its coach each effector must be (F, E, K), from
    the coach's distances (F, E, K) of one chain: f (W - x), which puts it at (1 - f) x + f W;
    with a ``lookahead`` (seconds), each eased in time over ``times`` within the acceleration
    v / (2 ``lookahead``), v the fastest switching of any of them (:mod:`trackcore.anticipation`)."""
    lift = np.stack([transition(coach_distance[..., k], c.thickness) * (c.thickness - coach_distance[..., k])
                     for k, c in enumerate(constraints)], axis=-1)
    if lookahead > 0:
        pairs = list(np.ndindex(*lift.shape[1:]))
        speed = max(switching_speed(lift[:, e, k], times, lookahead) for e, k in pairs)
        for e, k in pairs:
            lift[:, e, k] = eased_lift(lift[:, e, k], times, speed / (2 * lookahead))
    return lift


def _track(chain, times, figure, base, coach_points, constraints, lookahead, max_step, tolerance, damping):
    """The trainee's chain values (F, D), each effector's lift (F, E), and where it is in transition (F, E),
    from the coach's values of every DOF (F, V)."""
    tolerance = _tolerance(chain) if tolerance is None else tolerance
    coach_distance = np.stack([c.distance(coach_points) for c in constraints], axis=-1)  # (F, E, K)
    lift = lifts(coach_distance, constraints, times, lookahead)
    passing = ((lift > 0) & (coach_distance + lift > tolerance)).any(axis=-1)
    if lookahead > 0:
        trainee = _anticipating(chain, times, figure, base, constraints, lift, coach_distance, lookahead, tolerance,
                                damping)
    else:
        trainee = _online(chain, figure[:, chain.dofs], base, constraints, lift, coach_distance, max_step,
                          tolerance, damping)
    return trainee, lift.max(axis=-1), passing


def _online(chain, coach, base, constraints, lift, coach_distance, max_step, tolerance, damping):
    """The trainee's chain values (F, D), frame after frame, each from the last and the current coach."""
    base_r, base_t = base
    lifted = (lift > 0).any(axis=(1, 2))
    trainee = np.empty_like(coach)
    deviation = np.zeros(coach.shape[1])
    last = None
    for k in range(coach.shape[0]):
        target = coach[k]
        wanted, limits = np.zeros_like(deviation), None
        if lifted[k]:
            limits = _envelope(chain.limits, target)
            wanted = _correction(chain, target, lift[k], coach_distance[k], base_r[k], base_t[k], constraints,
                                 limits, tolerance, damping, last)
        if k > 0 and float(np.linalg.norm(wanted - deviation)) > max_step:
            # too far for one step (a constraint vanished far from the coach): track back
            wanted = deviation + clip_norm(wanted - deviation, max_step)
            limits = _envelope(chain.limits, target) if limits is None else limits
        theta = target + wanted
        if limits is not None:
            theta = _resolve_penetration(chain, theta, base_r[k], base_t[k], constraints, limits, tolerance,
                                         damping)
        trainee[k] = theta
        deviation = theta - target
        last = deviation if lifted[k] else None
    return trainee


def _anticipating(chain, times, figure, base, constraints, lift, coach_distance, lookahead, tolerance, damping):
    """The trainee's chain values (F, D): over each span of lifted frames the smoothest joint change
    that gives the lifts (:func:`trackcore.anticipation.smoothest`), from the frame-by-frame one; the
    coach elsewhere."""
    base_r, base_t = base
    coach = figure[:, chain.dofs]
    trainee = _online(chain, coach, base, constraints, lift, coach_distance, np.inf, tolerance, damping)
    rows = _lift_rows(chain, figure, constraints, lift, coach_distance)
    envelope = _envelope(chain.limits, coach)  # (F, D, 2)
    low, high = envelope[..., 0], envelope[..., 1]
    edges = np.flatnonzero(np.diff(np.r_[0, (lift > 0).any(axis=(1, 2)).astype(np.int8), 0]))
    for first, end in zip(edges[::2], edges[1::2]):
        span = slice(first, end)
        trainee[span] = coach[span] + smoothest(rows, times, first, end, trainee[span] - coach[span],
                                                (low[span] - coach[span], high[span] - coach[span]), lookahead,
                                                tolerance)
    values = figure.copy()
    values[:, chain.dofs] = trainee
    below = nearest_distance(positions(chain.hierarchy, values, chain.effectors), constraints) < -tolerance
    outside = (trainee < low) | (trainee > high)
    for k in np.flatnonzero(below.any(axis=1) | outside.any(axis=1)):  # what the search left over
        trainee[k] = _resolve_penetration(chain, np.clip(trainee[k], low[k], high[k]), base_r[k], base_t[k],
                                          constraints, envelope[k], tolerance, damping)
    return trainee


def _lift_rows(chain, figure, constraints, lift, coach_distance):
    """The rows of the anticipating correction, for :func:`trackcore.anticipation.smoothest`: every
    effector at least as far from each boundary as its coach plus its lift where it is lifted
    (these start held), and elsewhere not into the zone. ``figure`` (F, V) are the coach's values
    of every DOF of the hierarchy."""
    lifted = lift > 0
    goal = np.where(lifted, coach_distance + lift, np.array([c.thickness for c in constraints]))

    def rows(first, end, change):
        values = figure[first:end].copy()
        values[:, chain.dofs] += change
        world_r, world_t = forward_transforms(chain.hierarchy, values)
        points = world_t[:, chain.effectors]
        distance = np.stack([c.distance(points) for c in constraints], axis=-1)
        normal = np.stack([c.normal_at(points) for c in constraints], axis=-2)
        gradient = np.einsum("fekc,fecd->fekd", normal, chain.frame_jacobians(world_r, world_t))
        frame = np.broadcast_to(np.arange(end - first)[:, None, None], distance.shape).ravel()
        return (frame, gradient.reshape(-1, chain.size), (goal[first:end] - distance).ravel(),
                lifted[first:end].ravel())

    return rows


def _envelope(limits, values):
    """Joint limits (D, 2) widened to include ``values`` (D,) or (F, D), the coach's own, which may exceed
    them: (D, 2) or (F, D, 2)."""
    return np.stack([np.minimum(limits[:, 0], values), np.maximum(limits[:, 1], values)], axis=-1)


def _distances(chain, theta, base_r, base_t, constraints):
    points = chain.effector_positions(chain.pose(theta, base_r, base_t))
    return np.stack([c.distance(points) for c in constraints], axis=-1)


def _rows(chain, pose, constraints, active):
    """The main task's rows for the (effector, constraint) pairs set in ``active`` (E, K), in
    ``np.nonzero`` order: n^T J along each boundary's normal (R, D), and the distances d (R,)."""
    jacobian = chain.jacobian(pose)
    points = chain.effector_positions(pose)
    effector, constraint = np.nonzero(active)
    normals = np.empty((effector.size, 3))
    distances = np.empty(effector.size)
    for k, boundary in enumerate(constraints):
        chosen = constraint == k
        if chosen.any():
            normals[chosen] = boundary.normal_at(points[effector[chosen]])
            distances[chosen] = boundary.distance(points[effector[chosen]])
    return np.einsum("ri,rid->rd", normals, jacobian[effector]), distances


def _row_set(lift, predicted):
    """Lifted rows, plus for every effector without any, its nearest boundary (a row with zero residual)."""
    if lift.shape[1] == 1:
        return np.ones(lift.shape, dtype=bool)
    rows = lift > 0
    idle = ~rows.any(axis=1)
    if idle.any():
        rows[np.nonzero(idle)[0], np.argmin(predicted[idle], axis=1)] = True
    return rows


def _correction(chain, coach, lift, distance, base_r, base_t, constraints, limits, tolerance, damping, last=None,
                rounds=4):
    """The joint change from the coach's posture that puts each lifted effector at x + lift from
    its boundary (x: its coach's distance), the chain's other effectors keeping their distance
    along their nearest boundary.

    It starts from the last frame's change ``last`` and takes the step
    J+ (goal - now) + (I - J+ J) dz with dz = -last: the main task by damped least squares,
    the secondary one (back onto the coach) in its null space; then Newton rounds on the
    main task's remainder. The first frame of a correction (no ``last``) repeats the step
    from its own result until it stops moving: the step's fixed point, where the next frame
    starts, so the correction begins without a velocity jump.
    """
    rows = _row_set(lift, distance)
    goal = (distance + lift)[rows]

    def step_from(start):
        change = np.zeros(coach.size) if start is None else start.copy()
        for round_ in range(rounds):
            jacobian, now = _rows(chain, chain.pose(coach + change, base_r, base_t), constraints, rows)
            residual = goal - now
            secondary = -change if round_ == 0 and start is not None else None
            if secondary is None and np.abs(residual).max() <= tolerance:
                break
            change = change + limited_step(jacobian, residual, secondary, coach + change, limits, damping)
        return change

    if last is not None:
        return step_from(last)
    change = step_from(None)
    for _ in range(_SETTLE_ROUNDS):
        settled = step_from(change)
        if np.abs(settled - change).max() <= 1e-12:
            return settled
        change = settled
    return change


def _resolve_penetration(chain, theta, base_r, base_t, constraints, limits, tolerance, damping, rounds=4):
    """Push effectors still below a boundary (the linearization's remainder) back onto it."""
    for _ in range(rounds):
        distance = _distances(chain, theta, base_r, base_t, constraints)
        inside = distance < -tolerance
        if not inside.any():
            break
        rows = _row_set(inside.astype(float), distance)
        jacobian, now = _rows(chain, chain.pose(theta, base_r, base_t), constraints, rows)
        residual = np.where(inside[np.nonzero(rows)], -now, 0.0)
        theta = theta + limited_step(jacobian, residual, None, theta, limits, damping)
    return theta


__all__ = ["Correction", "coach_trainee", "correct", "deviations", "lifts", "nearest_distance"]
