"""The generator protocol, and a small base class that keeps a generator's parameters validated.

A generator has a ``name``, a ``params`` :class:`~trackcore.params.Schema`, ``reset(hierarchy,
**params)``, ``step(t, dt, inputs)`` returning values (or values and velocities) in ``dofs``
order, and ``set(**params)`` for a change while it runs; optionally ``targets()``, the goals it
reaches for (name -> 4x4 world transform, the IK target), which the runner publishes with each frame. Subclassing :class:`Generator` is
optional: any class with those members registers through the ``trackcore_generators`` hook.
"""

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Union

from trackcore.errors import ParameterError
from trackcore.params import Schema

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from trackcore.hierarchy import Hierarchy
    from trackcore.input import InputEvent

#: What ``step`` returns: values in ``dofs`` order, or values and velocities.
Step = Union["ArrayLike", tuple["ArrayLike", "ArrayLike"]]


class Generator:
    """Holds ``self.hierarchy`` and ``self.values`` (the validated parameters).

    Subclasses set ``name``, ``params`` and ``dofs`` and implement :meth:`start` (called by
    ``reset`` with the validated parameters), :meth:`step`, and, if a running change needs
    more than a new value in ``self.values``, :meth:`changed`.
    """

    name: str = ""
    summary: str = ""
    params: Schema = Schema()
    dofs: Sequence[str] = ()

    def __init__(self, hierarchy: "Hierarchy | None" = None, **params: object):
        self.hierarchy = None
        self.values = self.params.validate()
        if hierarchy is not None:
            self.reset(hierarchy, **params)
        elif params:
            raise ParameterError(f"{self.name}: parameters need a hierarchy to reset on")

    def reset(self, hierarchy: "Hierarchy", **params: object) -> "Generator":
        """Start over on ``hierarchy`` with ``params`` (the rest at their defaults)."""
        self.hierarchy = hierarchy
        self.values = self.params.validate(params)
        self.start()
        return self

    def set(self, **params: object) -> None:
        """Change parameters while running; the values are validated before anything changes."""
        changes = self.params.changes(params)
        self.values.update(changes)
        self.changed(changes)

    def start(self) -> None:
        """Prepare to step from t = 0 with ``self.hierarchy`` and ``self.values``."""

    def changed(self, changes: dict[str, object]) -> None:
        """React to parameters changed by :meth:`set` (``changes`` holds the new values)."""

    def step(self, t: float, dt: float, inputs: Mapping[str, "InputEvent"]) -> Step:
        """The values at ``t`` seconds, ``dt`` after the previous step (0 on the first); ``inputs`` holds
        the newest event of each input device by id."""
        raise NotImplementedError


def describe(cls: type) -> dict:
    """Plain data about a generator class: name, module, summary and parameter schema."""
    schema = getattr(cls, "params", None)
    doc_lines = (cls.__doc__ or "").strip().splitlines()
    return {"name": cls.name, "module": cls.__module__,
            "summary": getattr(cls, "summary", "") or (doc_lines[0] if doc_lines else ""),
            "params": schema.describe() if hasattr(schema, "describe") else []}


def create(name: str, hierarchy: "Hierarchy", params: Mapping[str, object] | None = None) -> Generator:
    """The registered generator ``name``, reset on ``hierarchy`` with ``params`` (a dict, validated)."""
    from trackcore import plugins

    found = plugins.generators()
    if name not in found:
        known = ", ".join(sorted(found)) or "none"
        raise ParameterError(f"no generator named {name!r} (registered: {known})")
    generator = found[name]()
    generator.reset(hierarchy, **(params or {}))
    return generator
