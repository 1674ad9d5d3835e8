"""How smoothly a correction switches: joint velocity jumps where its constraints come or go.

Measures for the case study and the benchmarks (the correction itself is
:mod:`trackcore.correct`). Velocities are those of the frame intervals, so a velocity step
counts whole at the frame where it happens; a jump therefore depends on the sampling: hard
switching's stays as the frame time shrinks, a smooth correction's shrinks with it.
"""

import numpy as np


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


__all__ = ["boundary_frames", "boundary_jumps", "crossing_speed", "velocity_jumps"]
