"""Helpers shared by the verbs: reading a motion with options, printing JSON, frame ranges."""

import json
import sys

import numpy as np

from trackcore import formats
from trackcore.errors import ParameterError


def add_scale(parser):
    parser.add_argument("--scale", type=float, default=1.0,
                        help="multiply BVH lengths by this factor on reading (BVH declares no unit)")


def read_motion(path, scale=1.0):
    """Read any motion file; the BVH scale applies to .bvh files only."""
    if str(path).lower().endswith(".bvh"):
        return formats.read(path, scale=scale)
    return formats.read(path)


def print_json(data):
    json.dump(data, sys.stdout, separators=(",", ":"), default=formats.plain)
    sys.stdout.write("\n")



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


def positive(value):
    """argparse type: a positive float."""
    number = float(value)
    if not number > 0:
        raise ValueError(value)
    return number
