"""File formats: BVH, the native .trk, CSV export; chosen by extension (see :func:`read`, :func:`write`)."""

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from trackcore.errors import FormatError

if TYPE_CHECKING:
    from trackcore.sequence import Motion


def read_bytes(path):
    """The bytes of a file, or a FormatError naming it and why it cannot be read."""
    try:
        with open(path, "rb") as handle:
            return handle.read()
    except OSError as error:
        raise FormatError(error.strerror or str(error), path) from None


def plain(value):
    """A numpy scalar or array as the Python value JSON and msgpack can hold (their ``default`` hook)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not plain data (numbers, strings, lists, maps)")


def _format_for(path):
    from trackcore import plugins
    suffix = Path(path).suffix.lower()
    for fmt in plugins.formats().values():
        if suffix in fmt.extensions:
            return fmt
    known = sorted({e for f in plugins.formats().values() for e in f.extensions})
    raise FormatError(f"unknown file type {suffix or '(none)'!r} (known: {', '.join(known)})", path)


def read(path: str | os.PathLike, **options: object) -> "Motion":
    """Read a motion file of any registered format, by extension."""
    if not Path(path).is_file():
        raise FormatError("No such file" if not Path(path).exists() else "not a file", path)
    fmt = _format_for(path)
    if not hasattr(fmt, "read"):
        raise FormatError(f"{fmt.name} files can be written, not read", path)
    return fmt.read(path, **options)


def write(path: str | os.PathLike, motion: "Motion", **options: object) -> None:
    """Write a motion file of any registered format, by extension."""
    fmt = _format_for(path)
    if not hasattr(fmt, "write"):
        raise FormatError(f"{fmt.name} files can be read, not written", path)
    return fmt.write(path, motion, **options)
