"""CSV export of sampled tracks: a ``time`` column, then one column per track (radians for angles).

Fields are quoted as RFC 4180 says (a name holding a comma, a quote or a line break is
put in quotes, its quotes doubled; lines end in CRLF); numbers are the shortest text
that reads back as the same double, or ``precision`` digits after the point.
"""

import csv
import io

from trackcore.formats.atomic import atomic_writer
from trackcore.formats.budget import TRACK_BYTES, check_fits
from trackcore.formats.bvh import number_format
from trackcore.sequence import frame_count


def write(path, motion, rate=None, names=None, precision=None):
    """Sample the motion's tracks at ``rate`` (default: nominal) and write them as CSV, atomically."""
    sequence = motion.sequence
    names = sequence.names if names is None else list(names)
    if rate is not None:
        check_fits(frame_count(sequence.duration, rate, "--rate"), TRACK_BYTES * (len(names) + 1), f"{path}: {rate:g} Hz")
    times, values = sequence.frames(names, rate)
    number = number_format(precision, ",")
    with atomic_writer(path, "w") as handle:
        handle.write(header(["time", *names]))
        for t, row in zip(times.tolist(), values.tolist()):
            handle.write(number([t, *row]) + "\r\n")


def header(fields):
    """One CSV line of text fields, quoted as RFC 4180 says, ending in CRLF."""
    out = io.StringIO()
    csv.writer(out, lineterminator="\r\n").writerow(fields)
    return out.getvalue()
