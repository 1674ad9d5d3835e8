"""Coach-Trainee as a generator: its input is a reference sequence (the coach), its output
the corrected trainee, sampled like any generator's (``record``, ``track run``).

The correction of the whole reference is computed at ``reset`` by
:func:`trackcore.correct.coach_trainee`; ``step`` then plays the trainee back, with its
recorded velocities. Give the reference as a motion file (``reference``) or, from
Python, as a Sequence (``CoachTrainee(hierarchy, sequence=...)``).
"""

from trackcore.constraints import floor
from trackcore.correct import coach_trainee
from trackcore.errors import ParameterError
from trackcore.generator import Generator
from trackcore.params import Param, Schema
from trackcore.plugins import hookimpl


class CoachTrainee(Generator):
    """Plays the reference motion corrected so the effectors stay above a floor."""

    name = "coach_trainee"
    summary = "the reference motion corrected so chosen effectors stay above a floor (Coach-Trainee)"
    params = Schema(
        Param("reference", str, "", help="the coach: a motion file whose hierarchy is the one given to reset"),
        Param("floor", float, 0.0, unit="units", help="the floor height the effectors stay above"),
        Param("thickness", float, 0.0, low=0, unit="units", help="transition zone thickness (0: hard switching)"),
        Param("effectors", str, "l_heel,l_toe_tip,r_heel,r_toe_tip", help="comma-separated effector nodes"),
        Param("chains", str, "", help="comma-separated chain roots (default: the joints below the root joint)"),
        Param("rate", float, 100.0, low=0, low_open=True, unit="Hz", help="rate the coach is sampled at"),
        Param("max_step", float, 0.25, low=0, low_open=True, unit="rad", help="largest step toward the coach"),
    )

    def __init__(self, hierarchy=None, sequence=None, **params):
        self._given = sequence
        super().__init__(hierarchy, **params)

    def start(self):
        v = self.values
        sequence = self._given if self._given is not None else self._read(v["reference"])
        names = [n.strip() for n in v["effectors"].split(",") if n.strip()]
        chains = [n.strip() for n in v["chains"].split(",") if n.strip()] or None
        self.correction = coach_trainee(sequence, self.hierarchy, [floor(v["floor"], v["thickness"])], names,
                                        chains, rate=v["rate"], max_step=v["max_step"])
        self.trainee = self.correction.sequence
        self.dofs = [d for d in self.hierarchy.dofs if d in self.trainee.channels]

    def _read(self, path):
        from trackcore import formats

        if not path:
            raise ParameterError("coach_trainee: give the reference motion (reference=FILE)")
        return formats.read(path).sequence

    def changed(self, changes):
        self.start()

    def step(self, t, dt, inputs):
        at = min(max(t + self.trainee.start, self.trainee.start), self.trainee.end)
        return (self.trainee.sample([at], self.dofs)[0], self.trainee.sample([at], self.dofs, derivative=True)[0])


@hookimpl
def trackcore_generators():
    return [CoachTrainee]
