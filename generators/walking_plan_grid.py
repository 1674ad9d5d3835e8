"""Plans solved ahead of time on a grid of RV and step length, shipped with the package.

Solving a plan (:mod:`generators.walking_plan`) takes seconds, too long for a live walk whose
speed changes continuously. For the model's own curves (no gains, offsets or measured curves)
on a figure with the built-in humanoid's proportions the plan depends only on RV and the step
length, so it is solved here once per point of a grid (each from its neighbour's plan, so the
grid follows one family of solutions) and read back by a cubic interpolation of the plans'
coefficients along RV (C2) and a linear one between step lengths: the walk takes its plan from it
at every step.

Rebuild after changing the plan's problem: ``python -m trackcore_generators.walking_plan_grid``.
"""

import functools
import sys
import zipfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from importlib import resources

import numpy as np
from scipy.interpolate import make_interp_spline

from trackcore.errors import FormatError
from trackcore.formats.atomic import atomic_writer

from .walking_plan import KNOTS, Plan

RVS = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.15, 1.3, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0])
STEPS = np.array([0.8, 1.0, 1.2])  # step-length factors (lambda)
FILE = "walking_plans.npz"
PROPORTION_TOLERANCE = 1e-6  # how near a figure's leg proportions must be the grid's


def _flat(plan):
    return np.r_[plan.legs.ravel(), plan.rho, plan.lam, plan.width]


def _plan(flat, report):
    k, h = KNOTS, KNOTS // 2
    return Plan(flat[:3 * k].reshape(k, 3), flat[3 * k:3 * k + h], flat[3 * k + h:3 * k + 2 * h],
                float(flat[-1]), report)


class PlanGrid:
    """The shipped plans: :meth:`at` (rv, step length) interpolates them; :meth:`fits` says whether a
    figure's proportions are the ones they were solved for."""

    def __init__(self, rvs, steps, plans, proportions):
        self.rvs, self.steps, self.proportions = rvs, steps, proportions
        self._columns = [make_interp_spline(rvs, plans[:, j], k=3) for j in range(len(steps))]

    @classmethod
    def load(cls):
        """The shipped grid: FileNotFoundError where the file is missing, a FormatError where it cannot be read."""
        source = resources.files(__package__).joinpath(FILE)
        with source.open("rb") as handle:
            try:
                data = np.load(handle)
                return cls(data["rvs"], data["steps"], data["plans"], data["proportions"])
            except (ValueError, KeyError, IndexError, EOFError, OSError, zipfile.BadZipFile) as error:
                raise FormatError(f"not a plan grid ({error}); reinstall trackcore, or rebuild it: "
                                  f"python -m {__name__}", source) from error

    def fits(self, proportions):
        return proportions.shape == self.proportions.shape and bool(
            np.abs(proportions - self.proportions).max() <= PROPORTION_TOLERANCE)

    def at(self, rv, step_length):
        """The plan at ``rv`` and ``step_length``: a cubic spline along RV (C2: a speed that changes
        smoothly changes the plan smoothly), linear between step lengths; clamped to the grid."""
        rv = min(max(rv, self.rvs[0]), self.rvs[-1])
        step = min(max(step_length, self.steps[0]), self.steps[-1])
        j = min(int(np.searchsorted(self.steps, step, side="right")) - 1, len(self.steps) - 2)
        u = (step - self.steps[j]) / (self.steps[j + 1] - self.steps[j])
        flat = self._columns[j](rv) * (1.0 - u) + self._columns[j + 1](rv) * u
        return _plan(flat, {"grid": True})


def proportions(geometry, ht):
    """A leg's geometry in units of Ht: what a plan depends on besides the curves."""
    return np.concatenate([np.ravel(v) for v in vars(geometry).values()]) / ht


def build(solve, workers=2):
    """Solve the grid: ``solve(rv, step_length, start)`` gives the plan solved from the plan ``start``
    (or None; it must be picklable). At step length 1 each RV's plan starts from the next higher RV's
    (so the column follows one family of solutions); the other step lengths' start from it, in
    ``workers`` processes."""
    plans = np.zeros((len(RVS), len(STEPS), 3 * KNOTS + KNOTS + 1))
    middle = int(np.flatnonzero(STEPS == 1.0)[0])
    previous = None
    for i in reversed(range(len(RVS))):
        previous = solve(float(RVS[i]), 1.0, previous)
        plans[i, middle] = _flat(previous)
        print(f"rv {RVS[i]:g} step 1: {previous.report}", file=sys.stderr, flush=True)
    jobs = {}
    with ProcessPoolExecutor(workers) as pool:
        for j, step in enumerate(STEPS):
            if j != middle:
                for i, rv in enumerate(RVS):
                    jobs[pool.submit(solve, float(rv), float(step), _plan(plans[i, middle], {}))] = (i, j)
        for done in as_completed(jobs):
            i, j = jobs[done]
            plans[i, j] = _flat(done.result())
            print(f"rv {RVS[i]:g} step {STEPS[j]:g}: {done.result().report}", file=sys.stderr, flush=True)
    return plans


@functools.cache
def _walker():
    from trackcore.figure import humanoid

    from .walking import Walking
    return Walking(humanoid(), feet="model")


def _solve(rv, step, start):
    walker = _walker()
    return walker.solve_plan(walker.targets_of(rv=rv, step_length=step), start)


def main():
    plans = build(_solve)
    walker = _walker()
    target = resources.files(__package__).joinpath(FILE)
    with atomic_writer(str(target)) as handle:  # an interrupted rebuild leaves the old grid
        np.savez_compressed(handle, rvs=RVS, steps=STEPS, plans=plans, proportions=proportions(walker.geom, walker.ht))
    print(f"wrote {target}", file=sys.stderr)


if __name__ == "__main__":
    main()
