"""Where a planted walk takes its plan from at each step, without ever waiting for a solve.

The model's own curves on the humanoid's proportions take their plan from the shipped grid
(:mod:`generators.walking_plan_grid`), read at the walk's current RV and step length at every
step. Anything else (gains, offsets, measured curves, other proportions) needs a solve: the
first plan is solved before the walk starts; a later change is solved in a background thread
while the walk goes on with the plan it has. Whenever the source changes (a solve arrives, the
parameters return to the grid's), the plan eases from the one walked to the new one with the
parameters' own smoothing, so no joint jumps.
"""

import threading

SOLVES_KEPT = 64  # solved plans kept for parameters met again (keyed by the parameters and figure)
_SOLVED = {}
_LOCK = threading.Lock()


class Planner:
    """``solve(targets, start)``: a plan solved for the parameters ``targets`` from the plan ``start``;
    ``grid``: the shipped grid, or None; ``on_grid(targets)``: whether the grid has ``targets``' plan;
    ``key(targets)``: what identifies a solve (None: do not keep it)."""

    def __init__(self, solve, grid, on_grid, key):
        self._solve, self._grid, self._on_grid, self._key = solve, grid, on_grid, key
        self._goal = None  # a solved plan, or None: the grid's at the current parameters
        self._from, self._progress = None, 1.0
        self._pending, self._arrived, self._generation = None, None, 0
        self._wanted, self._solving = None, False  # the newest (generation, targets, start) to solve; a worker on it
        self.plan = None

    def start(self, targets):
        """The first plan (solved now when the grid lacks it)."""
        self._goal = None if self._on_grid(targets) else self._solved(targets, self._grid_start(targets))
        self.plan = self._goal_at(targets)
        return self.plan

    def change(self, targets):
        """The parameters the walk now eases toward are ``targets``. One background solve runs at a
        time: changes made while it runs are solved after it, only the newest of them."""
        with _LOCK:
            self._generation += 1
            self._wanted = None
        if self._on_grid(targets):
            if self._goal is not None:
                self._ease_to(None)
            return
        known = _SOLVED.get(self._key(targets))
        if known is not None:
            self._ease_to(known)
            return
        with _LOCK:
            self._wanted = (self._generation, targets, self.plan)
            if self._solving:
                return
            self._solving = True
        self._pending = threading.Thread(target=self._work, name="walking-plan", daemon=True)
        self._pending.start()

    def _work(self):
        """Solve the newest wanted parameters until none are left (in the background thread)."""
        while True:
            with _LOCK:
                if self._wanted is None:
                    self._solving = False
                    return
                (generation, targets, start), self._wanted = self._wanted, None
            try:
                plan = self._solved(targets, start)
            except Exception as error:  # carried to the walk's thread: step() raises it
                plan = error
            with _LOCK:
                if generation == self._generation:
                    self._arrived = plan

    def wait(self):
        """Block until a background solve is in (for batch use and tests that need its result)."""
        if self._pending is not None:
            self._pending.join()

    def step(self, current, weight):
        """The plan at the walk's ``current`` parameters, the source's easing advanced by ``weight``; a
        background solve that failed raises its error here (once: the walk then goes on with its plan)."""
        with _LOCK:
            arrived, self._arrived = self._arrived, None
        if isinstance(arrived, Exception):
            raise arrived
        if arrived is not None:
            self._ease_to(arrived)
        goal = self._goal_at(current)
        if self._from is None:
            self.plan = goal
        else:
            self._progress += (1.0 - self._progress) * weight
            self.plan = self._from.blend(goal, self._progress)
            if self._progress > 1 - 1e-9:
                self._from = None
        return self.plan

    def _ease_to(self, goal):
        self._from, self._progress, self._goal = self.plan, 0.0, goal

    def _goal_at(self, current):
        return self._grid.at(current["rv"], current["step_length"]) if self._goal is None else self._goal

    def _grid_start(self, targets):
        return self._grid.at(targets["rv"], targets["step_length"]) if self._grid is not None else None

    def _solved(self, targets, start):
        key = self._key(targets)
        known = _SOLVED.get(key)  # one look-up: another walk's solve may evict it between two
        if known is not None:
            return known
        plan = self._solve(targets, start)
        if key is not None:
            with _LOCK:
                if len(_SOLVED) >= SOLVES_KEPT:
                    del _SOLVED[next(iter(_SOLVED))]
                _SOLVED[key] = plan
        return plan
