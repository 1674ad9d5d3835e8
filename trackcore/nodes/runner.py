"""The generator runner: steps a generator live at a fixed rate and publishes its frames.

Between steps it reads the bus: ``input/*`` events (the newest of each device is passed to
``step`` as ``inputs[device]``, an :class:`~trackcore.input.InputEvent`, and axis mappings
turn axes into parameters), and ``control/<node>`` messages, whose ``set`` map goes to the
generator's ``set`` (validated by its schema: a bad change is refused whole and counted).
"""

import importlib
import time
from dataclasses import dataclass

import numpy as np

from trackcore import plugins
from trackcore.errors import ParameterError, WireError
from trackcore.input import AXES, InputEvent
from trackcore.bus import messages
from trackcore.sequence import Motion, Sequence


@dataclass(frozen=True)
class AxisMap:
    """``AXIS=PARAM:LOW:HIGH``: an input axis in [-1, 1] drives ``param`` linearly from low to high."""

    axis: int
    param: str
    low: float
    high: float

    @classmethod
    def parse(cls, text):
        axis, _, rest = text.partition("=")
        parts = rest.split(":")
        if axis not in AXES or len(parts) != 3:
            raise ParameterError(f"--drive {text!r}: expected AXIS=PARAM:LOW:HIGH with AXIS one of {', '.join(AXES)}")
        try:
            return cls(AXES.index(axis), parts[0], float(parts[1]), float(parts[2]))
        except ValueError:
            raise ParameterError(f"--drive {text!r}: LOW and HIGH must be numbers") from None

    def value(self, event):
        return self.low + (event.axes[self.axis] + 1.0) / 2.0 * (self.high - self.low)


def generator_class(name):
    """A registered generator class by name, or any class given as ``module:Class``."""
    if ":" in name:
        module, _, attribute = name.partition(":")
        try:
            found = getattr(importlib.import_module(module), attribute)
        except (ImportError, AttributeError) as error:
            raise ParameterError(f"cannot load generator {name!r}: {error}") from None
        if not (isinstance(found, type) and all(hasattr(found, a) for a in ("params", "reset", "step"))):
            raise ParameterError(f"{name!r} is not a generator class (one with params, reset and step)")
        return found
    found = plugins.generators()
    if name not in found:
        raise ParameterError(f"no generator named {name!r} (registered: {', '.join(sorted(found)) or 'none'})")
    return found[name]


def load_generator(name, hierarchy, params):
    """The generator ``name`` reset on ``hierarchy`` with ``params`` (``k=v`` strings, validated)."""
    instance = generator_class(name)()
    instance.reset(hierarchy, **instance.params.parse(params))
    return instance


#: seconds late after which the runner says it has fallen behind real time
BEHIND = 0.2


class Runner:
    """Runs ``generator`` as ``figure`` on ``publisher``, listening on ``subscriber`` as node ``node``.

    Frame ``n`` is due at ``n / rate`` seconds after the start; a late frame is sent at once, never
    skipped. ``on_behind(seconds, n)`` hears when frames become :data:`BEHIND` seconds late (again
    only after the runner caught up); ``late`` counts the frames sent more than a period late.
    """

    def __init__(self, generator, publisher, subscriber, figure, node, rate=100.0, mappings=(), keep=False,
                 on_behind=None):
        self.generator = generator
        self.publisher = publisher
        self.subscriber = subscriber
        self.figure = figure
        self.control = f"control/{node}"
        self.rate = rate
        self.mappings = list(mappings)
        self.inputs = {}
        self.refused = 0
        self.late = 0
        self.on_behind = on_behind or (lambda seconds, n: None)
        self._behind = False
        self.kept = [] if keep else None
        self._targets = getattr(generator, "targets", None)  # optional in the protocol: asked once, not per frame
        hierarchy = generator.hierarchy
        self._dofs = list(generator.dofs)
        self.columns = hierarchy.dof_index(self._dofs)
        self.pose = np.array(hierarchy.rest_pose, dtype=float)
        self.skeleton = messages.skeleton(figure, hierarchy, rate)

    def run(self, stopped, duration=None):
        """Step until ``stopped()`` or ``duration`` seconds; return the number of frames sent."""
        self.publisher.send(f"skeleton/{self.figure}", self.skeleton, retain=True)
        start, n, dt = time.monotonic(), 0, 1.0 / self.rate
        while not stopped() and (duration is None or n / self.rate <= duration):
            self._listen(max(0.0, start + n * dt - time.monotonic()))
            self._publish(n, n / self.rate, 0.0 if n == 0 else dt)
            self._check_lateness(time.monotonic() - start - n * dt, n, dt)
            n += 1
        return n

    def _check_lateness(self, lateness, n, dt):
        if lateness > dt:
            self.late += 1
        if lateness > BEHIND and not self._behind:
            self._behind = True
            self.on_behind(lateness, n)
        elif lateness <= dt:
            self._behind = False

    def _listen(self, wait):
        deadline = time.monotonic() + wait
        while (message := self.subscriber.recv(max(0.0, deadline - time.monotonic()))) is not None:
            if message.kind == "input":
                self._input(message)
            elif message.topic == self.control:
                self._set(message["set"])
            if time.monotonic() >= deadline:
                break

    def _input(self, message):
        try:
            event = InputEvent.from_message(message.fields)
        except WireError:
            self.refused += 1
            return
        self.inputs[event.device] = event
        if self.mappings and event.kind == "motion":
            self._set({m.param: m.value(event) for m in self.mappings})

    def _set(self, changes):
        try:
            self.generator.set(**changes)
        except (ParameterError, TypeError):
            self.refused += 1

    def _publish(self, n, t, dt):
        out = self.generator.step(t, dt, self.inputs)
        values, velocities = out if isinstance(out, tuple) else (out, None)
        if list(self.generator.dofs) != self._dofs:  # a running change may change what it drives (a new IK chain)
            self._dofs = list(self.generator.dofs)
            self.columns = self.generator.hierarchy.dof_index(self._dofs)
        pose = self.pose.copy()
        pose[self.columns] = values
        rates = None
        if velocities is not None:
            rates = np.zeros_like(pose)
            rates[self.columns] = velocities
        targets = self._targets() if self._targets else None
        self.publisher.send(f"frame/{self.figure}", messages.frame(self.figure, self.skeleton["layout"], n, t, pose,
                                                                   rates, targets=targets))
        self.pose = pose  # a DOF the generator no longer drives holds its last value
        self.publisher.beat("running", frame=n, refused=self.refused, late=self.late)
        if self.kept is not None:
            self.kept.append((t, pose, rates))

    def recorded(self):
        """What was published, as a Motion (needs ``keep=True``)."""
        times = [t for t, _, _ in self.kept]
        values = np.array([p for _, p, _ in self.kept])
        rates = [r for _, _, r in self.kept]
        velocities = None if any(r is None for r in rates) else np.array(rates)
        hierarchy = self.generator.hierarchy
        sequence = Sequence.from_frames(times, hierarchy.dofs, values, velocities, rate=self.rate,
                                        meta={"generator": self.generator.name})
        return Motion(hierarchy, sequence, meta={"figure": self.figure})
