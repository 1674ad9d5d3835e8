"""The planted walk's plans: the grid shipped with the package, and a live walk that never waits for a solve."""

import threading
from importlib import resources

import numpy as np
import pytest

from trackcore_generators import walking, walking_plan_grid, walking_planner
from trackcore_generators.walking import Walking
from trackcore.errors import FormatError
from trackcore.sequence import record

RATE = 100.0


@pytest.fixture(scope="module")
def grid():
    return walking_plan_grid.PlanGrid.load()


def _coefficients(plan):
    return np.degrees(np.r_[plan.legs.ravel(), plan.rho, plan.lam])


NOT_ONE_FAMILY = pytest.mark.xfail(strict=True, reason=(
    "the plan's least squares has many local minima: neighbouring nodes of the shipped grid differ by up to "
    "149 degrees of coefficient and a solve from a node moves it (docs/generators.md, Not done)"))


@NOT_ONE_FAMILY
def test_the_shipped_grid_is_what_the_solve_returns_from_it(humanoid, grid):
    """Solving again from the grid's plan at RV 1 (what the build did from its neighbour) lands where it
    started: the shipped file is the current problem's solution, not a stale one."""
    walker = Walking(humanoid, feet="model")
    node = grid.at(1.0, 1.0)
    again = walker.solve_plan(walker.targets_of(rv=1.0), start=node)
    assert np.abs(_coefficients(again) - _coefficients(node)).max() < 0.5


def test_the_grid_serves_the_humanoid_of_any_height(grid):
    assert grid.fits(walking_plan_grid.proportions(*_geometry_and_ht()))


@NOT_ONE_FAMILY
def test_the_grid_follows_one_family_of_solutions(grid):
    """Neighbouring RVs' plans differ by a few degrees at most (a solve that jumped to another local
    minimum shows as tens)."""
    for step in grid.steps:
        plans = [_coefficients(grid.at(rv, step)) for rv in grid.rvs]
        assert max(np.abs(b - a).max() for a, b in zip(plans, plans[1:])) < 6.0


def _geometry_and_ht():
    from trackcore.figure import humanoid
    walker = Walking(humanoid(1.9), feet="model")
    return walker.geom, walker.ht


def test_a_speed_change_on_the_grid_never_solves(humanoid, grid, monkeypatch):
    def no_solve(*args, **kwargs):
        raise AssertionError("the walk solved a plan")
    monkeypatch.setattr(Walking, "solve_plan", no_solve)
    walker = Walking(humanoid, rv=1.0)
    record(walker, 0.5, RATE)
    walker.set(rv=2.2, step_length=1.1)
    record(walker, 1.5, RATE)
    expected = grid.at(walker.current["rv"], walker.current["step_length"])
    assert walker.current["rv"] == pytest.approx(2.2, abs=0.05)
    assert np.allclose(_coefficients(walker.plan), _coefficients(expected))


def test_a_personified_change_is_solved_in_the_background_and_eased_in(humanoid, monkeypatch):
    """The walk goes on with the plan it has while the solve runs, and eases onto the solved plan."""
    release, started = threading.Event(), threading.Event()
    solve = Walking.solve_plan
    monkeypatch.setattr(walking_planner, "_SOLVED", {})  # nothing solved before by another test

    def held_solve(self, targets, start=None):
        started.set()
        assert release.wait(30)
        return solve(self, targets, start)
    monkeypatch.setattr(Walking, "solve_plan", held_solve)
    walker = Walking(humanoid, rv=1.0)
    record(walker, 0.3, RATE)
    walker.set(knee_gain=1.15)
    assert started.wait(30)
    before = _coefficients(walker.plan)
    record(walker, 0.5, RATE)  # the solve is still held: the walk goes on, on the grid's plan
    assert np.allclose(_coefficients(walker.plan), before)
    release.set()
    walker.planner.wait()
    record(walker, 0.05, RATE)
    eased = _coefficients(walker.plan)
    record(walker, 3.0, RATE)
    solved = _coefficients(walker.plan)
    assert 0 < np.abs(eased - before).max() < np.abs(solved - before).max()


def test_a_background_solve_that_fails_raises_its_error_in_the_walk(humanoid, monkeypatch):
    """A failed solve is not lost in its thread: the walk's next step raises it, then walks on with its plan."""
    monkeypatch.setattr(walking_planner, "_SOLVED", {})

    def failing_solve(self, targets, start=None):
        raise np.linalg.LinAlgError("no plan for these gains")
    monkeypatch.setattr(Walking, "solve_plan", failing_solve)
    walker = Walking(humanoid, rv=1.0)
    record(walker, 0.1, RATE)
    before = _coefficients(walker.plan)
    walker.set(knee_gain=1.15)
    walker.planner.wait()
    with pytest.raises(np.linalg.LinAlgError, match="no plan for these gains"):
        walker.step(0.11, 1 / RATE, {})
    walker.step(0.12, 1 / RATE, {})
    assert np.allclose(_coefficients(walker.plan), before)


@pytest.mark.parametrize("damage", ["garbage", "truncated", "keys"])
def test_a_damaged_plan_grid_is_a_clear_error_naming_it(humanoid, tmp_path, monkeypatch, damage):
    shipped = (resources.files("trackcore_generators") / walking_plan_grid.FILE).read_bytes()
    damaged = tmp_path / "walking_plans.npz"
    if damage == "keys":
        np.savez(damaged, rvs=walking_plan_grid.RVS)
    else:
        damaged.write_bytes(b"not a plan grid" if damage == "garbage" else shipped[:2000])
    monkeypatch.setattr(walking_plan_grid, "FILE", str(damaged))
    walking._grid.cache_clear()
    try:
        with pytest.raises(FormatError, match="not a plan grid") as caught:
            Walking(humanoid)
    finally:
        walking._grid.cache_clear()
    assert str(damaged) in str(caught.value)


def test_changes_made_during_a_solve_wait_for_it_and_only_the_newest_is_solved(humanoid, grid, monkeypatch):
    """A slider dragged through personifications does not start a solve per change (each takes seconds:
    together they would stall the walk): one runs at a time, then the newest change's."""
    monkeypatch.setattr(walking_planner, "_SOLVED", {})
    release, started, solved = threading.Event(), threading.Event(), []

    def held_solve(self, targets, start=None):
        solved.append(targets["knee_gain"])
        started.set()
        assert release.wait(30)
        return grid.at(targets["rv"], targets["step_length"])
    monkeypatch.setattr(Walking, "solve_plan", held_solve)
    walker = Walking(humanoid, rv=1.0)
    for gain in (1.05, 1.1, 1.15, 1.2):
        walker.set(knee_gain=gain)
        walker.step(0.0, 1 / RATE, {})
    assert started.wait(30)
    assert solved == [1.05]  # the first change's solve is held: the later ones wait for it
    release.set()
    walker.planner.wait()
    assert solved == [1.05, 1.2]


def test_a_rebuild_writes_a_grid_that_loads_and_an_interrupted_one_leaves_the_old(tmp_path, monkeypatch):
    shipped = walking_plan_grid.PlanGrid.load()
    target = tmp_path / "walking_plans.npz"
    monkeypatch.setattr(walking_plan_grid, "FILE", str(target))
    plans = np.stack([np.stack([walking_plan_grid._flat(shipped.at(rv, step)) for step in walking_plan_grid.STEPS])
                      for rv in walking_plan_grid.RVS])
    monkeypatch.setattr(walking_plan_grid, "build", lambda solve: plans)
    walking_plan_grid.main()
    rebuilt = walking_plan_grid.PlanGrid.load()
    assert np.allclose(_coefficients(rebuilt.at(1.3, 0.9)), _coefficients(shipped.at(1.3, 0.9)))
    before = target.read_bytes()

    def interrupted(handle, **arrays):
        handle.write(b"half a grid")
        raise KeyboardInterrupt
    monkeypatch.setattr(np, "savez_compressed", interrupted)
    with pytest.raises(KeyboardInterrupt):
        walking_plan_grid.main()
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["walking_plans.npz"]
