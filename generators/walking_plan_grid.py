"""Plans solved ahead of time on a grid of RV and step length, shipped with the package.

Solving a plan (:mod:`generators.walking_plan`) takes seconds, too long for a live walk whose
speed changes continuously. For the model's own curves (no gains, offsets or measured curves)
on a figure with the built-in humanoid's proportions the plan depends only on RV and the step
length, so it is solved here once per point of a grid (each from its neighbour's plan, so the
grid follows one family of solutions) and read back by a cubic interpolation of the plans'
coefficients, C2 in RV and step length: the walk takes its plan from it at every step.

Rebuild after changing the plan's problem: ``python -m trackcore_generators.walking_plan_grid``.
"""

import sys
from importlib import resources

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from . import walking_model as model
from .walking_plan import KNOTS, Plan

RVS = np.round(np.r_[0.1:3.0001:0.1], 6)
STEPS = np.array([0.8, 0.9, 1.0, 1.1, 1.2])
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
        self._values = RegularGridInterpolator((rvs, steps), plans, method="cubic")

    @classmethod
    def load(cls):
        with resources.files(__package__).joinpath(FILE).open("rb") as handle:
            data = np.load(handle)
            return cls(data["rvs"], data["steps"], data["plans"], data["proportions"])

    def fits(self, proportions):
        return proportions.shape == self.proportions.shape and bool(
            np.abs(proportions - self.proportions).max() <= PROPORTION_TOLERANCE)

    def at(self, rv, step_length):
        """The plan at ``rv`` and ``step_length`` (clamped to the grid: below its lowest RV, the lowest's)."""
        point = [min(max(rv, self.rvs[0]), self.rvs[-1]), min(max(step_length, self.steps[0]), self.steps[-1])]
        return _plan(self._values([point])[0], {"grid": True})


def proportions(geometry, ht):
    """A leg's geometry in units of Ht: what a plan depends on besides the curves."""
    return np.concatenate([np.ravel(v) for v in vars(geometry).values()]) / ht


def build(solve):
    """Solve the grid: ``solve(rv, step_length, start)`` gives the plan solved from the plan ``start``
    (or None). Each RV's plan starts from the next higher's, at step length 1 first, then outward
    from each RV's plan at the step length next nearer 1."""
    plans = np.zeros((len(RVS), len(STEPS), 3 * KNOTS + KNOTS + 1))
    done = {}
    for j, step in sorted(enumerate(STEPS), key=lambda item: abs(item[1] - 1.0)):
        nearer = min((k for k in done if abs(STEPS[k] - 1.0) < abs(step - 1.0)),
                     key=lambda k: abs(STEPS[k] - step), default=None)
        previous = None
        for i in reversed(range(len(RVS))):
            start = previous if nearer is None else done[nearer][i]
            plan = solve(float(RVS[i]), float(step), start)
            plans[i, j] = _flat(plan)
            previous = plan
            print(f"rv {RVS[i]:g} step {step:g}: {plan.report}", file=sys.stderr, flush=True)
        done[j] = [_plan(p, {}) for p in plans[:, j]]
    return plans


def main():
    from trackcore.figure import humanoid

    from .walking import Walking

    walker = Walking(humanoid(), feet="model")

    def solve(rv, step, start):
        return walker.solve_plan(walker.targets_of(rv=rv, step_length=step), start)

    plans = build(solve)
    target = resources.files(__package__).joinpath(FILE)
    np.savez_compressed(str(target), rvs=RVS, steps=STEPS, plans=plans,
                        proportions=proportions(walker.geom, walker.ht))
    print(f"wrote {target}", file=sys.stderr)


if __name__ == "__main__":
    main()
