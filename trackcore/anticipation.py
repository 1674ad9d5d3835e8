"""The anticipating correction: offline, where the coach's whole motion is known.

The online correction (the paper's, from the current frame alone) asks each effector for a
lift p >= 0 along its boundary's normal, and the joints for the least change that gives it,
frame by frame. Where the coach meets the boundary at speed v the lift turns by v within the
zone's thickness W, so the joints' velocity changes by about v^2 dt / W per frame; and the
least joint change is itself jerky where the chain is near a singularity (a straight knee, a
foot pointing down), whatever the lift. Knowing the coach's future, two things are eased in
time, with ``lookahead`` L as their time scale:

- the lift: the least e >= p whose acceleration stays within a = v / (2 L), v the fastest a
  lift of the chain changes within L of where it leaves or returns to 0 (:func:`eased_lift`,
  :func:`switching_speed`). A switching at speed v then starts L before the zone and its
  velocity changes by a dt per frame, not v;
- the joints: over each span where a chain's effectors are lifted, the joint change is the
  smoothest that keeps every effector at least as far from its boundary as its lift asks (and
  the others out of the zone): it minimizes the integral of |delta''|^2 + |delta|^2 / L^4 (a
  smoothing spline of time scale L, holding the trainee near the coach), 0 beyond the span's
  ends (:func:`smoothest`). The constraints being inequalities, the joints do not have to hold
  an effector where it would rather be higher, which frees them near singularities.
"""

import numpy as np
from scipy import sparse
from scipy.linalg import solve_banded
from scipy.optimize import linprog

_ITERATIONS = 60  # steps toward the smoothest change, at most
_ROUNDS = 8  # of letting rows go and holding rows, in one step, at most
_ALLOWANCE = 100  # tolerances of violation a step may leave and still be taken
_SETTLED = 1e-3  # the relative gain of the objective below which a step that keeps the rows ends the search
_PULL = 1e-4  # the first step's pull toward the last change, against the largest weight of Q
_PINNED = 1e3  # the pull of a joint past its limit onto it, against the largest weight of Q


def switching_speed(required, times, lookahead):
    """The fastest ``required`` (F,) changes (per second) within ``lookahead`` of an instant where it
    leaves or returns to 0; 0 when it never does."""
    p, t = np.asarray(required, dtype=float), np.asarray(times, dtype=float)
    switching = np.flatnonzero((p[1:] > 0) != (p[:-1] > 0))
    if switching.size == 0:
        return 0.0
    instants = 0.5 * (t[switching] + t[switching + 1])
    middles = 0.5 * (t[1:] + t[:-1])
    after = np.searchsorted(instants, middles)
    gap = np.minimum(np.abs(middles - instants[np.maximum(after - 1, 0)]),
                     np.abs(middles - instants[np.minimum(after, instants.size - 1)]))
    return float(np.abs(np.diff(p) / np.diff(t))[gap <= lookahead].max())


def second_differences(times, first, end):
    """The velocity change (per second) at each frame of ``times[first:end]`` and at the frames just
    outside it, as a sparse operator on the values of those frames; the values outside are 0 (the
    ends of the sequence have no frame outside)."""
    frames = times.size
    low, high = max(first - 1, 1), min(end, frames - 2)
    k = np.arange(low, high + 1)
    before, after = times[k] - times[k - 1], times[k + 1] - times[k]
    neighbours = np.stack([k - 1, k, k + 1], axis=1)
    weights = np.stack([1 / before, -1 / before - 1 / after, 1 / after], axis=1)
    inside = (neighbours >= first) & (neighbours < end)
    rows = np.broadcast_to(np.arange(k.size)[:, None], neighbours.shape)[inside]
    return sparse.csr_matrix((weights[inside], (rows, neighbours[inside] - first)), shape=(k.size, end - first))


def eased_lift(required, times, curvature):
    """The least lift (F,) >= ``required`` whose acceleration stays within ``curvature``, a linear
    program (scipy's HiGHS); ``required`` itself where it is 0 throughout."""
    p, t = np.asarray(required, dtype=float), np.asarray(times, dtype=float)
    if not (p > 0).any() or p.size < 3:
        return p.copy()
    curvatures = sparse.diags(2 / (t[2:] - t[:-2])) @ second_differences(t, 0, p.size)
    bound = np.full(curvatures.shape[0], curvature)
    solution = linprog(np.gradient(t), A_ub=sparse.vstack([curvatures, -curvatures]), b_ub=np.r_[bound, bound],
                       bounds=np.column_stack([p, np.full(p.size, np.inf)]), method="highs")
    return np.maximum(solution.x, p) if solution.status == 0 else p.copy()


def smoothest(linearize, times, first, end, start, bounds, lookahead, tolerance):
    """The smoothest joint change (N, D) over frames ``first`` to ``end`` - 1 that keeps every row
    ``linearize(first, end, change)`` gives, from ``start`` (N, D). A row is a distance that must
    not fall below a goal; for every row the callback returns its frame (counted from ``first``),
    gradient (D,), gap (goal minus distance: > 0 is a violation) and whether it starts held (an
    effector lifted). ``bounds`` (low, high), each (N, D), are the change's joint limits.

    It minimizes the sum of the squared velocity changes per frame plus (dt / L^2)^2 times the
    squared change (the quadratic form Q), and is 0 outside the frames (not beyond the sequence's
    ends). Each step solves that with the rows linearized about the last change (a quadratic
    program whose held rows are found by active sets: a row that holds its effector down is let
    go, a row broken is held; a joint taken past a limit is held on it, and let go when the rest of
    the objective pulls it back inside), and a pull toward the last change (a trust region:
    weakened after a step that kept the rows within a hundred tolerances or twice the last step's
    gaps, strengthened after one that did not), until a step that keeps the rows gains less than a
    thousandth of the objective, or for at most :data:`_ITERATIONS` steps. A step taken may raise
    the objective (its rows' active set changed), so the change returned is the best taken
    (:func:`_rank`), not the last: on a long span the search can go on changing rows far from
    settling (4000 frames of the humanoid's walk at 400 Hz)."""
    frames, dofs = start.shape
    step = float(np.mean(np.diff(times))) if times.size > 1 else 1.0
    smooth = sparse.kron(second_differences(times, first, end), sparse.eye(dofs), format="csr")
    program = _Program(smooth.T @ smooth + (step / lookahead ** 2) ** 2 * sparse.eye(frames * dofs), bounds)
    change = start.copy()
    rows = linearize(first, end, change)
    held = rows[3].copy()
    pull = _PULL * program.scale
    allowed = _ALLOWANCE * tolerance
    best = change, program.broken(rows, change), program.value(change)
    for _ in range(_ITERATIONS):
        trial, trial_held = program.solve(rows, held, change, pull)
        tried = linearize(first, end, trial)
        broken = program.broken(tried, trial)
        if broken <= max(2 * program.broken(rows, change), allowed):
            gained = program.value(change) - program.value(trial)
            change, rows, held, pull = trial, tried, trial_held, pull / 4
            best = min(best, (change, broken, program.value(change)), key=lambda c: _rank(c, tolerance, allowed))
            if abs(gained) <= _SETTLED * program.value(change) and broken <= tolerance:
                break
        else:
            pull *= 4
    return best[0]


def _rank(candidate, tolerance, allowed):
    """The order of the changes :func:`smoothest` has taken: those that keep every row within the
    tolerance by their objective, then those within the allowance by their objective, then the
    others by how far they break a row (what breaks a row beyond the tolerance is mended frame by
    frame afterwards, which is not smooth)."""
    _, broken, value = candidate
    if broken <= tolerance:
        return 0, value
    return (1, value) if broken <= allowed else (2, broken)


class _Program:
    """The quadratic program of a step of :func:`smoothest`, solved as a banded system."""

    def __init__(self, objective, bounds):
        coo = sparse.coo_matrix(objective)
        self.quadratic = coo.tocsr()
        self.objective = coo.row, coo.col, coo.data
        self.scale = float(coo.diagonal().max())
        self.low, self.high = bounds
        self.pinned = np.zeros(self.low.shape, dtype=bool)  # joints that went past a limit

    def value(self, change):
        """Half the quadratic form Q of ``change``."""
        flat = change.ravel()
        return 0.5 * float(flat @ (self.quadratic @ flat))

    def broken(self, rows, change):
        """The largest violation of a row or a joint limit at ``change``."""
        beyond = np.maximum(self.low - change, change - self.high).max(initial=0.0)
        return max(float(rows[2].max(initial=0.0)), float(beyond))

    def solve(self, rows, held, change, pull):
        """The step's change and its held rows: rows that hold their effector down are let go and
        broken ones held, until neither is left (or a few rounds). A joint that the last change took
        past a limit is pinned on it; one that the last change, pinned, left inside (the rest of the
        objective pulls it off the limit) is let go."""
        frame, gradient, gap, _ = rows
        wanted = gap + np.einsum("rd,rd->r", gradient, change[frame])
        inside = (change > self.low) & (change < self.high)
        self.pinned = (self.pinned & ~inside) | (change < self.low) | (change > self.high)
        held = held.copy()
        solved = change
        for _ in range(_ROUNDS):
            solved, pushing = self._equalities(frame, gradient, wanted, held, change, pull)
            broken = np.einsum("rd,rd->r", gradient, solved[frame]) < wanted - 1e-12 * (1 + np.abs(wanted))
            if not pushing.any() and not (broken & ~held).any():
                break
            held[pushing] = False
            held |= broken & ~pushing
        return solved, held

    def _equalities(self, frame, gradient, wanted, held, change, pull):
        """The change of least Q, plus ``pull`` times its squared distance to ``change`` and a stiff pull
        of the pinned joints to where ``change`` has them within their limits, that keeps the held rows
        with equality; and which of those push (their multiplier holds the effector down). The
        unknowns are ordered frame by frame (its joints, then its held rows' multipliers), which
        makes the system banded."""
        frames, dofs = change.shape
        index = np.flatnonzero(held)
        at = frame[index]
        before = np.r_[0, np.cumsum(np.bincount(at, minlength=frames))[:-1]]  # held rows of the earlier frames
        joint = (np.arange(frames)[:, None] * dofs + before[:, None] + np.arange(dofs)).ravel()
        row = at * dofs + before[at] + dofs + (np.arange(index.size) - before[at])
        row_joint = joint[at[:, None] * dofs + np.arange(dofs)].ravel()
        pinned = self.pinned.ravel()
        diagonal = pull + _PINNED * self.scale * pinned
        q_rows, q_columns, q_values = self.objective
        lines = np.r_[joint[q_rows], joint, np.repeat(row, dofs), row_joint, row]
        columns = np.r_[joint[q_columns], joint, row_joint, np.repeat(row, dofs), row]
        values = np.r_[q_values, diagonal, gradient[index].ravel(), gradient[index].ravel(),
                       np.full(index.size, -1e-12)]
        width = int(np.abs(lines - columns).max(initial=0))
        banded = np.zeros((2 * width + 1, joint.size + row.size))
        np.add.at(banded, (width + lines - columns, columns), values)
        right = np.zeros(joint.size + row.size)
        limited = np.clip(change, self.low, self.high).ravel()
        right[joint] = pull * change.ravel() + _PINNED * self.scale * pinned * limited
        right[row] = wanted[index]
        pushing = np.zeros(held.size, dtype=bool)
        try:
            unknowns = solve_banded((width, width), banded, right, check_finite=False)
        except np.linalg.LinAlgError:
            return change, pushing
        pushing[index] = unknowns[row] > 0
        return unknowns[joint].reshape(frames, dofs), pushing


__all__ = ["eased_lift", "second_differences", "smoothest", "switching_speed"]
