"""The edit operations the page may ask for, checked field by field and applied with the core tools.

An operation is a JSON map from the page (``{"op": "set_value", "keys": [...]}``). Nothing
in it is taken on trust: track names must be the figure's, key indices must exist, numbers
must be finite, files must be motion files. Keys are named by track and index into the
sequence the edit starts from; the server turns them into instants. Every operation
returns an :class:`Edit` (a new sequence and the history label) or raises a TrackError
whose message goes back to the page; the sequence it started from never changes.
"""

from dataclasses import dataclass, field
import math

import numpy as np

from trackcore import edit, formats
from trackcore.compose import blend, concat, root_heading, rotational_tracks
from trackcore.compress import compress_motion
from trackcore.display import in_degrees, resolve_tolerance
from trackcore.constraints import Cylinder, Plane, Sphere, floor
from trackcore.correct import coach_trainee
from trackcore.errors import TrackError
from trackcore.euler import euler_filter
from trackcore.same_figure import require_same_figure
from trackcore.nodes.studio import scoped
from trackcore.nodes.studio.session import motion_path
from trackcore.track import SlopeMode

MODES = tuple(mode.name.lower() for mode in SlopeMode)
RETIME = ("single", "shift", "squeeze-stretch")
MAX_KEYS = 100_000  # keys one operation may name


class OperationError(TrackError):
    """An operation the page should not have sent (a missing field, a wrong type, an unknown name)."""


@dataclass
class Edit:
    label: str
    sequence: object
    originals: dict | None = None  # None: the history's originals carry over
    summary: dict = field(default_factory=dict)  # figures the page shows (compress, correct)


# -- fields -------------------------------------------------------------------------------------

_MISSING = object()


def number(message, key, default=_MISSING, positive=False):
    value = message.get(key, default)
    if value is _MISSING:
        raise OperationError(f"{key}: missing")
    if value is None and default is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise OperationError(f"{key}: expected a finite number, not {value!r}"[:200])
    if positive and not value > 0:
        raise OperationError(f"{key}: must be positive, not {value:g}")
    return float(value)


def choice(message, key, choices, default=_MISSING):
    value = message.get(key, default)
    if value is _MISSING:
        raise OperationError(f"{key}: missing")
    if value not in choices:
        raise OperationError(f"{key}: expected one of {', '.join(map(str, choices))}, not {value!r}"[:200])
    return value


def vector(value, what, length=3):
    if not isinstance(value, list) or len(value) != length:
        raise OperationError(f"{what}: expected {length} numbers")
    return [number({what: x}, what) for x in value]


def names_in(message, key, known, what="track", allow_none=False):
    """A list of names, each one of ``known`` (a set); None stays None when ``allow_none``."""
    value = message.get(key)
    if value is None and allow_none:
        return None
    if not isinstance(value, list) or not value or len(value) > MAX_KEYS:
        raise OperationError(f"{key}: expected a list of {what} names")
    unknown = [repr(n)[:80] for n in value if not isinstance(n, str) or n not in known]
    if unknown:
        raise OperationError(f"no {what} named {', '.join(unknown[:3])}")
    return list(dict.fromkeys(value))


def key_refs(sequence, message, key="keys", fields=()):
    """``[{dof, index, <fields>}]`` as ``(name, instant, {field: number})`` in ``sequence``."""
    items = message.get(key)
    if not isinstance(items, list) or not items or len(items) > MAX_KEYS:
        raise OperationError(f"{key}: expected a list of keys")
    return [key_ref(sequence, item, fields) for item in items]


def key_ref(sequence, item, fields=()):
    if not isinstance(item, dict):
        raise OperationError("a key is a map {dof, index}")
    name, index = item.get("dof"), item.get("index")
    if not isinstance(name, str) or name not in sequence.channels:
        raise OperationError(f"no track named {repr(name)[:80]}")
    ch = sequence.channels[name]
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < ch.index.size:
        raise OperationError(f"track {name!r} has no key {repr(index)[:40]} (it has {ch.index.size})")
    return name, float(sequence.times[ch.index[index]]), {f: number(item, f) for f in fields}


def _by_instant(refs):
    """Key references grouped by instant: {instant: {name: fields}}, in time order."""
    grouped = {}
    for name, at, values in refs:
        grouped.setdefault(at, {})[name] = values
    return dict(sorted(grouped.items()))


def _count(n, one, many):
    return one if n == 1 else f"{many} ({n})"


# -- key values ----------------------------------------------------------------------------------

def set_values(session, sequence, message):
    """``keys: [{dof, index, value}]``: each key takes its value (track units)."""
    refs = key_refs(sequence, message, fields=("value",))
    for at, tracks in _by_instant(refs).items():
        values = {name: fields["value"] for name, fields in tracks.items()}
        sequence = scoped.on_tracks(sequence, list(values), edit.set_value, at, values)
    return Edit(_count(len(refs), "move key", "move keys"), sequence)


def set_slope(session, sequence, message):
    """``dof, index, slope``: the key's slope (units per second); it becomes FREE."""
    name, at, fields = key_ref(sequence, message, ("slope",))
    return Edit("slope", scoped.on_tracks(sequence, [name], edit.set_slope, at, fields["slope"]))


def set_mode(session, sequence, message):
    """``keys: [{dof, index}], mode``: one of the six slope modes."""
    mode = choice(message, "mode", MODES)
    for at, tracks in _by_instant(key_refs(sequence, message)).items():
        sequence = scoped.on_tracks(sequence, list(tracks), edit.set_mode, at, mode)
    return Edit(f"slope mode {mode}", sequence)


def insert(session, sequence, message):
    """``dofs, at``: a key on each track at ``at`` with the curve's value (a new track: the rest pose)."""
    known = set(session.hierarchy.dofs) | set(sequence.channels)
    names = names_in(message, "dofs", known)
    at = number(message, "at")
    present = [n for n in names if n in sequence.channels]
    if present:
        sequence = scoped.on_tracks(sequence, present, edit.insert_key, at)
    pose = dict(zip(session.hierarchy.dofs, session.hierarchy.rest_pose))
    sequence = add_tracks(sequence, at, {n: float(pose.get(n, 0.0)) for n in names if n not in sequence.channels})
    return Edit(_count(len(names), "insert key", "insert keys"), sequence)


def add_tracks(sequence, at, values):
    """New tracks (name -> value) of one key each at ``at``, after the tracks of ``sequence``."""
    if not values:
        return sequence
    new = {name: edit.Keys(np.array([at]), np.array([value]), np.zeros(1), np.array([SlopeMode.CARDINAL], np.int8),
                           0.0) for name, value in values.items()}
    return scoped.merge(sequence, edit.assemble(sequence, new))


def remove(session, sequence, message):
    """``keys: [{dof, index}]``: remove them (a track keeps at least one key)."""
    refs = key_refs(sequence, message)
    for at, tracks in _by_instant(refs).items():
        sequence = scoped.on_tracks(sequence, list(tracks), edit.remove_key, at)
    return Edit(_count(len(refs), "remove key", "remove keys"), sequence)


def set_key(session, sequence, message):
    """The inspector: ``dof, index`` and any of ``t`` (single move), ``v``, ``s`` (the key becomes FREE)."""
    name, at, _ = key_ref(sequence, message)
    t, v, s = (number(message, k, None) for k in ("t", "v", "s"))
    if t is None and v is None and s is None:
        raise OperationError("give t, v or s")
    if t is not None and t != at:
        sequence = edit.move_key(sequence, at, t, [name])
        at = t
    if v is not None:
        sequence = scoped.on_tracks(sequence, [name], edit.set_value, at, v)
    if s is not None:
        sequence = scoped.on_tracks(sequence, [name], edit.set_slope, at, s)
    return Edit("key " + ", ".join(k for k, x in (("t", t), ("v", v), ("s", s)) if x is not None), sequence)


def move_key(session, sequence, message):
    """``dof, index, to`` and optional ``value``: the key to another time (single mode) and value."""
    name, at, _ = key_ref(sequence, message)
    to, value = number(message, "to"), number(message, "value", None)
    if to != at:
        sequence = edit.move_key(sequence, at, to, [name])
    if value is not None:
        sequence = scoped.on_tracks(sequence, [name], edit.set_value, to, value)
    return Edit("move key", sequence)


# -- key times --------------------------------------------------------------------------------------

def retime(session, sequence, message):
    """``mode, at, to`` (+ ``side`` for shift, ``left``/``right`` for squeeze-stretch), on ``dofs`` or all."""
    mode = choice(message, "mode", RETIME)
    at, to = number(message, "at"), number(message, "to")
    dofs = names_in(message, "dofs", set(sequence.channels), allow_none=True)
    if mode == "single":
        out = edit.move_key(sequence, at, to, dofs)
    elif mode == "shift":
        out = edit.shift_keys(sequence, at, to, choice(message, "side", ("before", "after"), "before"), dofs)
    else:
        out = edit.squeeze_stretch(sequence, at, to, number(message, "left", None), number(message, "right", None),
                                   dofs)
    return Edit(f"retime {mode}", out)


# -- tools ----------------------------------------------------------------------------------------------

def compress(session, sequence, message):
    """``tolerance`` (text as on the command line: "1%", "0.5"), ``metric``, ``method``: as `track compress`."""
    metric = choice(message, "metric", ("position", "max", "area"), "position")
    method = choice(message, "method", ("refit", "track1994"), "refit")
    tolerance = message.get("tolerance", "1%")
    if not isinstance(tolerance, (str, int, float)) or isinstance(tolerance, bool) or len(str(tolerance)) > 40:
        raise OperationError("tolerance: expected a number or a percentage like 1%")
    motion = session.motion_of(sequence)
    bound = resolve_tolerance(motion.hierarchy, sequence.names, str(tolerance), metric)
    compressed, report = compress_motion(motion, bound, method, metric)
    originals = dict(session.history.current.originals)
    for name, ch in sequence.channels.items():
        if compressed.sequence.channels[name].index.size < ch.index.size and name not in originals:
            originals[name] = (sequence.times[ch.index], ch.values)
    summary = {"tool": "compress", "tolerance": str(tolerance), "metric": metric, "method": method,
               **in_degrees(report.figures(motion.hierarchy))}
    return Edit(f"compress {tolerance} {metric}", compressed.sequence, originals, summary)


def euler(session, sequence, message):
    """The Euler filter on every rotation track."""
    return Edit("Euler filter", euler_filter(sequence, session.hierarchy))


def constraint(item, thickness):
    """One constraint from the page: floor, plane, sphere or cylinder, by numbers."""
    if not isinstance(item, dict):
        raise OperationError("a constraint is a map with a kind")
    kind = choice(item, "kind", ("floor", "plane", "sphere", "cylinder"))
    inside = bool(item.get("inside", False)) if isinstance(item.get("inside", False), bool) else None
    if inside is None:
        raise OperationError("inside: expected true or false")
    if kind == "floor":
        return floor(number(item, "height", 0.0), thickness)
    if kind == "plane":
        return Plane(vector(item.get("point"), "point"), vector(item.get("normal"), "normal"), thickness)
    if kind == "sphere":
        return Sphere(vector(item.get("center"), "center"), number(item, "radius"), inside, thickness)
    return Cylinder(vector(item.get("point"), "point"), vector(item.get("axis"), "axis"), number(item, "radius"),
                    inside, thickness)


def correct(session, sequence, message):
    """``constraints, effectors`` (+ ``chains``, ``thickness``, ``rate``, ``max_step``): as `track correct`."""
    thickness = number(message, "thickness", 0.0)
    if thickness < 0:
        raise OperationError(f"thickness must be >= 0, not {thickness:g}")
    items = message.get("constraints")
    if not isinstance(items, list) or not items or len(items) > 64:
        raise OperationError("constraints: add at least one constraint")
    constraints = [constraint(item, thickness) for item in items]
    nodes = {node.name for node in session.hierarchy.nodes}
    effectors = names_in(message, "effectors", nodes, "node")
    chains = names_in(message, "chains", nodes, "node", allow_none=True)
    correction = coach_trainee(sequence, session.hierarchy, constraints, effectors, chains,
                               rate=number(message, "rate", None, positive=True),
                               max_step=number(message, "max_step", 0.25, positive=True))
    summary = {"tool": "correct", "frames": int(correction.times.size), "units": session.hierarchy.units,
               "effectors": correction.effectors,
               "chains": correction.chains, "constraints": [c.describe() for c in constraints],
               **correction.summary()}
    return Edit(f"correct ({len(constraints)} constraint{'s' if len(constraints) > 1 else ''})",
                correction.sequence, {}, summary)


def _second(session, message):
    """The second motion of concat and blend: a motion file of this figure, as the verbs require."""
    path = motion_path(message.get("file"))
    labels = (str(session.path or "the open motion"), str(path))
    return require_same_figure(session.opened, formats.read(path), labels).sequence


def concatenate(session, sequence, message):
    """``file, mode, delay``: the file's motion after this one, as `track concat`."""
    mode = choice(message, "mode", ("absolute", "relative"), "absolute")
    heading = root_heading(session.hierarchy)
    out = concat(sequence, _second(session, message), mode=mode, delay=number(message, "delay", 0.0),
                 tracks=[n for n in heading if n], heading=heading)
    return Edit(f"concat {mode}", out, {})


def blend_with(session, sequence, message):
    """``file, start, end, mode, tolerance``: blend into the file's motion over [start, end], as `track blend`
    (a given tolerance is degrees for rotations and file units for the other tracks; none: the core's)."""
    mode = choice(message, "mode", ("absolute", "relative"), "absolute")
    given = number(message, "tolerance", None, positive=True)
    second = _second(session, message)
    h = session.hierarchy
    if message.get("euler_filter", True) is not False:
        sequence, second = euler_filter(sequence, h), euler_filter(second, h)
    rotational = rotational_tracks(h, sequence.names)
    options = {} if given is None else {"tolerance": {n: math.radians(given) if n in rotational else given
                                                      for n in set(sequence.names) | set(second.names)}}
    heading = root_heading(h)
    out = blend(sequence, second, number(message, "start"), number(message, "end"), rotational=rotational,
                mode=mode, tracks=[n for n in heading if n], heading=heading, **options)
    return Edit(f"blend {mode}", out, {})


# -- takes from the bus --------------------------------------------------------------------------------

def splice_take(sequence, take, start):
    """``take`` (a Sequence from 0) placed at ``start``: its tracks' keys replace theirs over its span."""
    end = start + take.duration
    tracks = edit.all_keys(sequence)
    for name, keys in edit.all_keys(take).items():
        keys.times = keys.times - take.start + start
        held = tracks.get(name)
        if held is not None:
            outside = (held.times < start - edit.TIME_TOLERANCE) | (held.times > end + edit.TIME_TOLERANCE)
            order = np.argsort(np.concatenate([held.times[outside], keys.times]), kind="stable")
            keys = edit.Keys(*(np.concatenate([a[outside], b])[order] for a, b in (
                (held.times, keys.times), (held.values, keys.values), (held.slopes, keys.slopes),
                (held.modes, keys.modes))), keys.tension)
        tracks[name] = keys
    return edit.assemble(sequence, tracks)


EDITS = {
    "set_value": set_values, "set_slope": set_slope, "set_mode": set_mode, "insert": insert, "remove": remove,
    "set_key": set_key, "move_key": move_key, "retime": retime, "compress": compress, "euler": euler,
    "correct": correct, "concat": concatenate, "blend": blend_with,
}
#: operations that may take seconds: run away from the server's event loop
SLOW = {"compress", "correct", "concat", "blend", "euler"}
#: operations that may be previewed before they are applied
PREVIEW = {"compress", "correct"}
