"""File formats: BVH, the native .trk, CSV export; chosen by extension (see :func:`read`, :func:`write`)."""

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from trackcore.errors import FormatError

if TYPE_CHECKING:
    from trackcore.sequence import Motion

START_TOLERANCE = 1e-9  # seconds: a start closer to 0 than this is 0
EVERYTHING = frozenset({"keys", "start", "scalars", "takes"})


def read_bytes(path):
    """The bytes of a file, or a FormatError naming it and why it cannot be read."""
    try:
        with open(path, "rb") as handle:
            return handle.read()
    except OSError as error:
        raise FormatError(error.strerror or str(error), path) from None


def json_safe(value):
    """``value`` with numpy data made plain and every NaN or infinity made None (JSON has neither)."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "f" and not np.all(np.isfinite(value)):
            value = np.where(np.isfinite(value), value.astype(object), None)
        return value.tolist()
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def plain(value):
    """A numpy scalar or array as the Python value JSON and msgpack can hold (their ``default`` hook)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not plain data (numbers, strings, lists, maps)")


def format_for(path):
    """The registered format of a path, by its extension: a built-in one without loading the plugins (whose
    generators import scipy), so that reading or writing a file starts quickly; any other among the plugins'."""
    from trackcore import plugins
    from trackcore.formats.plugin import trackcore_formats as built_in

    suffix = Path(path).suffix.lower()
    for fmt in built_in():
        if suffix in fmt.extensions:
            return fmt
    for fmt in plugins.formats().values():
        if suffix in fmt.extensions:
            return fmt
    known = sorted({e for f in plugins.formats().values() for e in f.extensions})
    raise FormatError(f"unknown file type {suffix or '(none)'!r} (known: {', '.join(known)})", path)


def read(path: str | os.PathLike, **options: object) -> "Motion":
    """Read a motion file of any registered format, by extension."""
    if not Path(path).is_file():
        raise FormatError("No such file" if not Path(path).exists() else "not a file", path)
    fmt = format_for(path)
    if not hasattr(fmt, "read"):
        raise FormatError(f"{fmt.name} files can be written, not read", path)
    return fmt.read(path, **options)


def write(path: str | os.PathLike, motion: "Motion", **options: object) -> None:
    """Write a motion file of any registered format, by extension."""
    fmt = format_for(path)
    if not hasattr(fmt, "write"):
        raise FormatError(f"{fmt.name} files can be read, not written", path)
    return fmt.write(path, motion, **options)


def cannot_hold(fmt, sequence=None, keys=False):
    """What the format ``fmt`` would lose, said as a sentence (None when nothing).

    A format class may declare ``holds``, a set among ``"keys"`` (key times and slopes, not
    just frames at a rate), ``"start"`` (a start time other than 0), ``"scalars"`` (tracks that
    are no DOF of the figure) and ``"takes"`` (further sequences); one that does not declare it
    is taken to hold them all. ``keys``: the keys themselves are the result.
    """
    holds = getattr(fmt, "holds", EVERYTHING)
    if keys and "keys" not in holds:
        return (f"{fmt.name} files hold frames at a fixed rate, not keys, so the keys would be sampled back "
                "to every frame; write .trk to keep them")
    if sequence is not None and "start" not in holds and abs(sequence.start) > START_TOLERANCE:
        return (f"{fmt.name} files start at 0 s and this motion starts at {sequence.start:g} s; write .trk to "
                f"keep its timing (or shift it to 0 first: track retime --mode shift --at {sequence.start:g} "
                "--to 0 --side after)")
    return None


def left_out(fmt, motion):
    """What of ``motion`` the format ``fmt`` leaves out when it writes the rest (scalar tracks, further
    takes), said as a sentence (None when nothing)."""
    holds = getattr(fmt, "holds", EVERYTHING)
    dofs = set(motion.hierarchy.dofs) if motion.hierarchy is not None else set()
    scalars = [] if "scalars" in holds else [n for n in motion.sequence.names if n not in dofs]
    takes = 0 if "takes" in holds else len(motion.extra_sequences)
    if not (scalars or takes):
        return None
    lost = ([f"the scalar track{'s' if len(scalars) > 1 else ''} {', '.join(scalars)}"] if scalars else []) + \
           ([f"{takes} further take{'s' if takes > 1 else ''}"] if takes else [])
    return f"{fmt.name} files do not hold {' or '.join(lost)}: not written (write .trk to keep them)"
