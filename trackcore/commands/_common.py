"""Helpers shared by the verbs: options spelled once, reading and writing motions safely, JSON, frame ranges."""

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from trackcore import formats
from trackcore.errors import ParameterError


# -- argparse types -------------------------------------------------------------------------------

def _checked(value, kind, accept, what):
    """``value`` converted by ``kind`` if ``accept`` takes it; else argparse's error naming ``what``."""
    try:
        number = kind(value)
    except ValueError:
        number = None
    if number is None or not accept(number):
        raise argparse.ArgumentTypeError(f"{value!r} is not {what}")
    return number


def positive(value):
    """argparse type: a positive finite number."""
    return _checked(value, float, lambda x: x > 0 and math.isfinite(x), "a positive finite number")


def finite(value):
    """argparse type: a finite number."""
    return _checked(value, float, math.isfinite, "a finite number")


def digits(value):
    """argparse type: a number of digits after the point, 0 to 17."""
    return _checked(value, int, lambda x: 0 <= x <= 17, "a whole number of digits from 0 to 17")


def count(value):
    """argparse type: a whole number, 0 or more."""
    number = int(value)
    if number < 0:
        raise ValueError(value)
    return number


def port(value):
    """argparse type: a TCP port, 0 to 65535 (0: any free port)."""
    number = int(value)
    if not 0 <= number <= 65535:
        raise ValueError(value)
    return number


def node(value):
    """argparse type: a node name on the bus (one topic segment)."""
    if not value or "/" in value or "\0" in value:
        raise ValueError(value)
    return value


def names(value):
    """argparse type: comma-separated names (spaces around them ignored)."""
    found = [name.strip() for name in value.split(",") if name.strip()]
    if not found:
        raise argparse.ArgumentTypeError(f"{value!r} names nothing (expected names separated by commas)")
    return found


# -- options spelled the same way in every verb ---------------------------------------------------

def add_scale(parser):
    parser.add_argument("--scale", type=positive, default=1.0,
                        help="multiply BVH lengths by this positive factor on reading (BVH declares no unit)")


def add_dofs(parser, help):
    parser.add_argument("--dofs", type=names, action="extend", metavar="A,B", help=help)


def add_output(parser, name="output", help="where to write the result (.bvh, .trk or .csv, by extension)"):
    """The output path, and the options every writing verb shares."""
    parser.add_argument(name, help=f"{help}; written atomically, never over an input unless --in-place")
    parser.add_argument("--in-place", action="store_true",
                        help="allow the output to be one of the inputs (replaced atomically)")
    add_precision(parser)


def add_precision(parser):
    parser.add_argument("--precision", type=digits, metavar="N",
                        help=".bvh and .csv: N digits after the point (default: exact, the shortest text "
                             "that reads back as the same number)")


def add_map(parser):
    parser.add_argument("--map", metavar="FILE",
                        help='a TOML or JSON file whose [joints] table renames the second motion\'s joints to '
                             'the first\'s: name_in_second = "name_in_first"')


def add_json(parser, help="print the result as JSON"):
    parser.add_argument("--json", action="store_true", help=help)


# -- reading and writing --------------------------------------------------------------------------

def read_motion(path, scale=1.0):
    """Read any motion file; the BVH scale applies to .bvh files only."""
    if str(path).lower().endswith(".bvh"):
        return formats.read(path, scale=scale)
    return formats.read(path)


def read_pair(args):
    """The verb's ``first`` and ``second`` motions (``--scale`` applying to both), the second renamed by
    ``--map``; refused unless they are of one figure (the first difference is named)."""
    from trackcore.same_figure import read_joint_map, require_same_figure

    mapping = read_joint_map(args.map) if getattr(args, "map", None) else None
    first, second = read_motion(args.first, args.scale), read_motion(args.second, args.scale)
    return first, require_same_figure(first, second, (args.first, args.second), mapping)


def check_output(output, inputs, in_place=False, keys=False):
    """Refuse an output that is a folder, or the same file as an input however it is spelled
    (relative path, symbolic or hard link), unless ``in_place`` (None: the verb has no --in-place);
    with ``keys``, one whose format cannot hold keys. Call it before the work."""
    output = Path(output)
    if output.is_dir():
        raise ParameterError(f"{output}: is a folder; give a file name to write")
    lost = formats.cannot_hold(formats.format_for(output), keys=keys) if keys else None
    if lost:
        raise ParameterError(f"{output}: {lost}")
    if not output.exists() or in_place:
        return
    for given in inputs:
        try:
            same = os.path.samefile(output, given)
        except OSError:
            continue
        if same:
            offer = "" if in_place is None else ", or --in-place to replace the input"
            raise ParameterError(f"{output}: is the input {given}; give another output{offer}")


def write_motion(args, motion, output=None, keys=False, timing=True, **options):
    """Write ``motion`` to the verb's output (``args.output`` unless ``output``) with its --precision:
    :func:`write_checked`."""
    write_checked(args.output if output is None else output, motion, getattr(args, "precision", None), keys,
                  timing, **options)


def write_checked(output, motion, precision=None, keys=False, timing=True, **options):
    """Write ``motion`` to ``output`` with ``precision`` digits (None: exact), refusing what the format cannot hold.

    ``keys``: the result's keys are the point (compression), so a format that samples frames is refused;
    ``timing``: a start time the format cannot hold is refused (False: the verb documents that it starts
    such a file at 0 s). Scalar tracks or further takes the format does not hold are named in a warning.
    """
    fmt = formats.format_for(output)
    lost = formats.cannot_hold(fmt, motion.sequence if timing else None, keys)
    if lost:
        raise ParameterError(f"{output}: {lost}")
    if precision is not None:
        if not getattr(fmt, "text", False):
            raise ParameterError(f"{output}: --precision applies to text formats (.bvh, .csv); "
                                 f"{fmt.name} keeps every number exactly")
        options["precision"] = precision
    dropped = formats.left_out(fmt, motion)
    if dropped:
        print(f"track: warning: {output}: {dropped}", file=sys.stderr)
    formats.write(output, motion, **options)


# -- printing -------------------------------------------------------------------------------------

def print_json(data):
    json.dump(formats.json_safe(data), sys.stdout, separators=(",", ":"), allow_nan=False)
    sys.stdout.write("\n")


def length_units(hierarchy, angle=None):
    """The ``units`` map of a verb's JSON: the figure's length unit (None when the file declares none),
    and the unit of its angles when it holds any that carry no unit in their names."""
    return {"length": hierarchy.units or None, **({"angle": angle} if angle else {})}


# -- frames ---------------------------------------------------------------------------------------

def check_sampling(sequence, rate, bytes_per_frame, option="--rate"):
    """Refuse, saying how big it would be, sampling ``sequence`` at ``rate`` Hz when its frames of
    ``bytes_per_frame`` each would not fit in memory (before anything is allocated)."""
    from trackcore.formats.budget import check_fits
    from trackcore.sequence import frame_count

    if rate is not None and sequence.times.size:
        check_fits(frame_count(sequence.duration, rate, option), bytes_per_frame, f"{option} {rate:g}")


def frame_range(text, count):
    """Frame numbers selected by ``A:B`` (B excluded, either omitted) or a single ``A``."""
    if not text:
        return np.arange(count)
    try:
        if ":" in text:
            first, _, last = text.partition(":")
            return np.arange(count)[slice(int(first) if first else None, int(last) if last else None)]
        frame = int(text)
    except ValueError:
        raise ParameterError(f"--frames {text!r}: expected A:B with whole numbers") from None
    if not -count <= frame < count:
        raise ParameterError(f"--frames {frame}: the motion has {count} frames")
    return np.arange(count)[[frame]]
