"""CSV export of sampled tracks: a ``time`` column, then one column per track (radians for angles)."""

import numpy as np

from trackcore.formats.atomic import atomic_writer


def write(path, motion, rate=None, names=None):
    """Sample the motion's tracks at ``rate`` (default: nominal) and write them as CSV, atomically."""
    sequence = motion.sequence
    names = sequence.names if names is None else list(names)
    times, values = sequence.frames(names, rate)
    with atomic_writer(path, "w") as handle:
        handle.write(",".join(["time"] + [_quote(n) for n in names]) + "\n")
        if times.size:
            np.savetxt(handle, np.column_stack([times, values]), fmt="%.9g", delimiter=",")


def _quote(name):
    return f'"{name}"' if any(c in name for c in ',"') else name
