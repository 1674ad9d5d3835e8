"""Coach-Trainee correction: a duplicate of the figure (the trainee) tracks a reference motion
(the coach) through the secondary task of IK, while half-space constraints on end
effectors are the main task (Boulic & Thalmann 1992).

At each frame, for each chain, dz = theta_coach - theta_trainee (half the gradient of
the squared distance to the coach) would bring the trainee onto the coach, where each
constrained effector is at distance x from its boundary; f = f(x). The main task has one
row per effector and active constraint, along the boundary normal, asking for the
displacement f dx + (1 - f) J dz with dx = W - d (onto the zone's outer edge): the
effector ends at (1 - f) x + f W. The step

    dtheta = J+ (f dx + (1 - f) J dz) + (I - J+ J) dz

is taken from the coach's posture plus the last frame's deviation, as
J+ (goal - now) + (I - J+ J)(-deviation): the main task by damped least squares, the
secondary task (back onto the coach) in its null space with the exact projector; a few
Newton rounds then remove the linearization's remainder of the main task. While one
effector of a chain is constrained, the others keep their distance along their nearest
boundary (rows with zero residual), so rows never appear or vanish during a correction.
Where no constraint is active the step is dz itself: the trainee is the coach. Each
frame's whole step is norm-limited to ``max_step``; when that bites (the coach jumped,
or a constraint vanished far from it) the trainee tracks back to the coach, and any
penetration left is pushed back onto the boundary.
"""

from dataclasses import dataclass, field

import numpy as np

from trackcore.errors import EditError, HierarchyError, ParameterError
from trackcore.constraints import in_transition, transition
from trackcore.ik import Damping, clip_norm, limited_step
from trackcore.jacobian import Chain
from trackcore.kinematics import forward_transforms, positions
from trackcore.sequence import Sequence, dof_values

_SETTLE_ROUNDS = 8  # at most, for the first frame of a correction to reach the step's fixed point


@dataclass
class Correction:
    """A correction's frames: the coach and trainee values (F, C) of the ``dofs`` corrected,
    each effector's activity f (F, E) and its signed distance to the nearest boundary
    for the coach and the trainee (F, E), the recorded trainee ``sequence``; ``chains``
    maps each chain's root to its effectors, ``columns`` to the columns of ``dofs`` it drives;
    ``transition`` (F, E) marks where an effector's trainee is on its way through a
    transition zone (between free and on the boundary)."""

    times: np.ndarray
    dofs: list
    effectors: list
    coach: np.ndarray
    trainee: np.ndarray
    activity: np.ndarray
    coach_distance: np.ndarray
    trainee_distance: np.ndarray
    sequence: Sequence
    chains: dict = field(default_factory=dict)
    tolerance: float = 0.0
    columns: dict = field(default_factory=dict)
    transition: np.ndarray = None

    def summary(self):
        """Before (the coach) and after (the trainee): violating frames, deepest penetration, largest deviation."""
        return {"before": _figures(self.coach_distance, self.coach, self.coach, self.dofs, self.tolerance),
                "after": _figures(self.trainee_distance, self.trainee, self.coach, self.dofs, self.tolerance)}


def _figures(distance, values, coach, dofs, tolerance):
    below = distance < -tolerance
    deviation = np.abs(values - coach)
    worst = np.unravel_index(np.argmax(deviation), deviation.shape) if deviation.size else (0, 0)
    return {"violating_frames": int(below.any(axis=1).sum()),
            "deepest_penetration": float(max(0.0, -distance.min())) if distance.size else 0.0,
            "largest_deviation": float(deviation.max()) if deviation.size else 0.0,
            "largest_deviation_dof": dofs[worst[1]] if deviation.size and deviation.max() > 0 else None}


def correct(sequence, hierarchy, constraints, effectors, chains=None, **options):
    """The trainee's motion (values and velocities) as a new Sequence; see :func:`coach_trainee`."""
    return coach_trainee(sequence, hierarchy, constraints, effectors, chains, **options).sequence


def coach_trainee(sequence, hierarchy, constraints, effectors, chains=None, *, rate=None, max_step=0.25,
                  tolerance=None, damping=Damping()):
    """Correct ``sequence`` (the coach) on ``hierarchy`` so ``effectors`` respect ``constraints``.

    ``chains`` names the root node of each IK chain (default: for each effector, the
    joint just below the figure's root joint, e.g. the hip); every effector is moved by
    the chain whose root is its nearest listed ancestor. ``rate`` resamples the coach
    (default: its own frames); ``max_step`` bounds the joint-space norm of each step
    toward the coach; ``tolerance`` is the penetration left after a frame's correction
    (default: 1e-5 of the chain's length). Joints stay within their limits, widened at
    each frame to include the coach's own value.
    """
    h = hierarchy
    constraints = list(constraints)
    effectors = [h.nodes[h.index(e)].name for e in effectors]
    if not constraints or not effectors:
        raise EditError("a correction needs at least one constraint and one effector")
    if not max_step > 0:
        raise ParameterError(f"max_step must be positive, not {max_step}")
    if rate is not None and not (rate > 0 and np.isfinite(rate)):
        raise ParameterError(f"rate must be a positive number of Hz, not {rate}")
    times = sequence.frame_times(rate)
    if times.size == 0:
        raise EditError("the sequence has no frames to correct")
    driven = [name for name in h.dofs if name in sequence.channels]
    coach = dof_values(h, sequence, times)
    built = _chains(h, effectors, chains, set(driven))
    world_r, world_t = forward_transforms(h, coach)
    trainee = coach.copy()
    activity = np.zeros((times.size, len(effectors)))
    passing = np.zeros((times.size, len(effectors)), dtype=bool)
    for chain in built:
        columns = [effectors.index(h.nodes[e].name) for e in chain.effectors]
        trainee[:, chain.dofs], activity[:, columns], passing[:, columns] = _track(
            chain, coach[:, chain.dofs], chain.base_transforms(world_r, world_t), world_t[:, chain.effectors],
            constraints, max_step, tolerance, damping)
    corrected = sorted(int(d) for chain in built for d in chain.dofs)
    described = {"constraints": [c.describe() for c in constraints], "effectors": effectors,
                 "chains": {h.nodes[c.root].name: [h.nodes[e].name for e in c.effectors] for c in built}}
    sequence_out = _record(sequence, times, trainee, [h.dofs[d] for d in corrected], corrected, rate,
                           {**sequence.meta, "correction": described})
    return Correction(
        times, [h.dofs[d] for d in corrected], effectors, coach[:, corrected], trainee[:, corrected], activity,
        nearest_distance(positions(h, coach, effectors), constraints),
        nearest_distance(positions(h, trainee, effectors), constraints), sequence_out,
        sequence_out.meta["correction"]["chains"], tolerance if tolerance is not None else _tolerance(built[0]),
        {h.nodes[c.root].name: [corrected.index(int(d)) for d in c.dofs] for c in built}, passing)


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


def compressed(correction, hierarchy, tolerance="0.1%"):
    """The trainee's sequence through the compression filter (position metric; default 0.1% of body height)."""
    from trackcore.compress import compress, resolve_tolerance

    names = correction.sequence.names
    bound = resolve_tolerance(hierarchy, names, tolerance, "position")
    return compress(correction.sequence, bound, metric="position", hierarchy=hierarchy)


def write_plots(correction, hierarchy, directory, tolerance="0.1%"):
    """Coach vs trainee tracks (sampled and compressed) of the first chain's joints, and the
    coach and trainee effector paths (side view), as PNG files in ``directory``; returns their paths."""
    from pathlib import Path

    from trackcore.plot import plot_paths, plot_tracks

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    coach = Sequence.from_frames(correction.times, correction.dofs, correction.coach, rate=correction.sequence.rate)
    trainee = Sequence.from_frames(correction.times, correction.dofs, correction.trainee,
                                   rate=correction.sequence.rate)
    shown = _plotted_dofs(correction, hierarchy)
    tracks = plot_tracks({"coach": coach, "trainee": trainee}, dofs=shown, out=out / "tracks_sampled.png",
                         keys=False, hierarchy=hierarchy, title="coach vs trainee (sampled)")
    keys = compressed(correction, hierarchy, tolerance)
    packed = plot_tracks({"coach": coach, f"trainee, {keys.key_count()} keys": keys}, dofs=shown,
                         out=out / "tracks_compressed.png", hierarchy=hierarchy,
                         title="coach vs compressed trainee")
    h = hierarchy
    trainee_full = dof_values(h, correction.sequence, correction.times)
    coach_full = trainee_full.copy()
    coach_full[:, h.dof_index(correction.dofs)] = correction.coach
    paths = {}
    for label, values in (("coach", coach_full), ("trainee", trainee_full)):
        world = positions(h, values, correction.effectors)
        paths.update({f"{label} {name}": world[:, k] for k, name in enumerate(correction.effectors)})
    feet = plot_paths(paths, out=out / "effector_paths.png", plane="zy", width=1200, height=500,
                      title="effector paths, side view (z forward, y up)")
    return [tracks["out"], packed["out"], feet["out"]]


def _plotted_dofs(correction, hierarchy):
    """For each joint of the first chain (hip, knee, ankle, toe), its DOF the correction moved most."""
    root = next(iter(correction.chains))
    effector = correction.chains[root][-1]
    nodes = set(hierarchy.chain(root, effector))
    deviation = np.abs(correction.trainee - correction.coach).max(axis=0)
    shown = []
    for group in hierarchy.groups:
        members = [hierarchy.nodes[n].name for n in group.nodes if n in nodes]
        columns = [correction.dofs.index(m) for m in members if m in correction.dofs]
        if columns:
            shown.append(correction.dofs[max(columns, key=lambda c: deviation[c])])
    return shown


def velocity_jumps(times, values):
    """Each frame's largest change of a joint's velocity (F,): the velocities are those of the
    frame intervals, (theta[k+1] - theta[k]) / dt, so a velocity step shows whole at the frame
    where it happens (central differences would split it in two halves); 0 at the end frames."""
    out = np.zeros(np.shape(values)[0])
    if out.size > 2:
        velocity = np.diff(values, axis=0) / np.diff(times)[:, None]
        out[1:-1] = np.abs(np.diff(velocity, axis=0)).max(axis=1)
    return out


def boundary_frames(distance, window=2, transition=None):
    """The frames where a constraint comes or goes: within ``window`` frames on either side of
    the frame interval where a distance (F, E) changes sign (the coach crossing a boundary)
    and, given ``transition`` (F, E), of every frame where an effector is on its way through
    a transition zone."""
    marked = np.zeros(distance.shape[0], dtype=bool)
    marked[:-1] = (np.sign(distance[1:]) != np.sign(distance[:-1])).any(axis=1)
    if transition is not None:
        marked |= transition.any(axis=1)
    frames = np.nonzero(marked)[0]
    near = frames[:, None] + np.arange(1 - window, window + 1)[None]
    return np.unique(np.clip(near, 0, distance.shape[0] - 1))


def boundary_jumps(correction, window=2):
    """The largest frame-to-frame velocity change of a chain's joints where that chain's
    constraints come or go (:func:`boundary_frames`), over all chains: of the trainee (the
    case study's figure), of the correction, trainee - coach (what the switching adds), and
    of the coach itself (its own curvature, which the trainee inherits)."""
    c = correction
    out = dict.fromkeys(("trainee", "correction", "coach"), 0.0)
    for root, members in c.chains.items():
        feet = [c.effectors.index(m) for m in members]
        near = boundary_frames(c.coach_distance[:, feet], window, c.transition[:, feet])
        if near.size == 0 or c.times.size < 3:
            continue
        columns = c.columns[root]
        for key, values in (("trainee", c.trainee), ("correction", c.trainee - c.coach), ("coach", c.coach)):
            out[key] = max(out[key], float(velocity_jumps(c.times, values[:, columns])[near].max()))
    return out


def crossing_speed(correction):
    """The coach's fastest approach to or departure from a boundary where it crosses one (distance per second).

    Hard switching stops (or starts) that speed v at once. Against a coach that keeps it
    through a zone of thickness W, which the trainee enters with the coach's velocity and
    must not cross, the trainee's velocity changes by at least v^2 dt / 2W per frame: the
    zone's jump is 10x smaller only if W >= 5 v dt (a coach turning round inside asks less)."""
    c = correction
    if c.times.size < 2:
        return 0.0
    speed = np.abs(np.gradient(c.coach_distance, c.times, axis=0))
    crossing = np.sign(c.coach_distance[1:]) != np.sign(c.coach_distance[:-1])
    return float(np.maximum(speed[1:], speed[:-1])[crossing].max()) if crossing.any() else 0.0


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


def _track(chain, coach, base, coach_points, constraints, max_step, tolerance, damping):
    """The trainee's chain values (F, D), each effector's activity (F, E), and where it is in transition (F, E)."""
    base_r, base_t = base
    frames = coach.shape[0]
    tolerance = _tolerance(chain) if tolerance is None else tolerance
    coach_distance = np.stack([c.distance(coach_points) for c in constraints], axis=-1)  # (F, E, K)
    coach_activity = np.stack([transition(coach_distance[..., k], c.thickness)
                               for k, c in enumerate(constraints)], axis=-1)
    quiet = ~(coach_activity > 0).any(axis=(1, 2))
    passing = np.stack([in_transition(coach_distance[..., k], c.thickness)
                        for k, c in enumerate(constraints)], axis=-1).any(axis=-1)
    trainee = np.empty_like(coach)
    activity = np.zeros((frames, len(chain.effectors)))
    theta = None
    last = None
    for k in range(frames):
        target = coach[k]
        wanted, limits = target, None
        if not quiet[k]:
            limits = _envelope(chain.limits, target)
            wanted = target + _correction(chain, target, coach_activity[k], coach_distance[k], base_r[k], base_t[k],
                                          constraints, limits, tolerance, damping, last)
            activity[k] = coach_activity[k].max(axis=1)
        if theta is not None and float(np.linalg.norm(wanted - theta)) > max_step:
            # too far for one step (the coach jumped, or a constraint vanished far away): track back
            wanted = theta + clip_norm(wanted - theta, max_step)
            limits = _envelope(chain.limits, target) if limits is None else limits
        if limits is not None:
            wanted = _resolve_penetration(chain, wanted, base_r[k], base_t[k], constraints, limits, tolerance,
                                          damping)
        theta = wanted.copy()
        trainee[k] = theta
        last = None if quiet[k] else theta - target
    return trainee, activity, passing


def _envelope(limits, values):
    """Joint limits (D, 2) widened to include ``values`` (the coach's own, which may exceed them)."""
    return np.column_stack([np.minimum(limits[:, 0], values), np.maximum(limits[:, 1], values)])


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


def _row_set(f, predicted):
    """Active rows, plus for every effector without any, its nearest boundary (a row with zero residual)."""
    if f.shape[1] == 1:
        return np.ones(f.shape, dtype=bool)
    rows = f > 0
    idle = ~rows.any(axis=1)
    if idle.any():
        rows[np.nonzero(idle)[0], np.argmin(predicted[idle], axis=1)] = True
    return rows


def _correction(chain, coach, f, distance, base_r, base_t, constraints, limits, tolerance, damping, last=None,
                rounds=4):
    """The joint change from the coach's posture that puts each constrained effector at
    (1 - f) x + f W from its boundary (x: its coach's distance), the chain's other
    effectors keeping their distance along their nearest boundary.

    It starts from the last frame's change ``last`` and takes the step
    J+ (goal - now) + (I - J+ J) dz with dz = -last: the main task by damped least squares,
    the secondary one (back onto the coach) in its null space; then Newton rounds on the
    main task's remainder. The first frame of a correction (no ``last``) repeats the step
    from its own result until it stops moving: the step's fixed point, where the next frame
    starts, so the correction begins without a velocity jump.
    """
    rows = _row_set(f, distance)
    effector, constraint = np.nonzero(rows)
    weight = f[effector, constraint]
    edge = np.array([c.thickness for c in constraints])[constraint]
    goal = (1 - weight) * distance[effector, constraint] + weight * edge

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


__all__ = ["Correction", "boundary_frames", "boundary_jumps", "coach_trainee", "compressed", "correct",
           "crossing_speed", "nearest_distance", "velocity_jumps", "write_plots"]
