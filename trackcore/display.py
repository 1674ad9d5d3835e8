"""Figures as people write and read them, for the verbs and the studio (the tools take and give track units).

A tolerance is written as a length in file units or as a percentage of the body height
(``1%``; of its largest extent for a figure without height), and for the value metrics in degrees for rotations; the compression's errors
over rotations are read in degrees.
"""

import math

import numpy as np

from trackcore.compress import body_height
from trackcore.errors import ParameterError
from trackcore.kinematics import positions


def parse_tolerance(spec, metric="position"):
    """A tolerance as written: (number, percent), ``percent`` when it ends in % (a share of the body height)."""
    text = str(spec).strip()
    percent = text.endswith("%")
    try:
        number = float(text[:-1] if percent else text)
    except ValueError:
        raise ParameterError(f"tolerance {spec!r} is not a number (or a percentage like 1%)") from None
    if not number > 0 or not np.isfinite(number):
        raise ParameterError(f"tolerance must be a positive number, not {spec!r}")
    if percent and metric != "position":
        raise ParameterError("a percentage tolerance is a share of the body height: use it with --metric position")
    return number, percent


def resolve_tolerance(hierarchy, names, spec, metric="position"):
    """A tolerance as written, in the units :func:`trackcore.compress.compress` takes.

    For ``position``: a length in file units, or a percentage of the body height ("1%").
    For ``max``/``area``: degrees for rotational DOFs, file units for the other tracks.
    """
    number, percent = parse_tolerance(spec, metric)
    if metric == "position":
        return number / 100.0 * reference_length(hierarchy, spec) if percent else number
    return {n: math.radians(number) if hierarchy.is_rotational(n) else number for n in names}


def reference_length(hierarchy, spec="1%"):
    """The length a percentage tolerance ``spec`` is a share of: the body height at the rest pose, or, for a
    figure without height there (every joint at one level), the largest extent of its joints."""
    height = body_height(hierarchy)
    if height > 0:
        return height
    rest = positions(hierarchy, hierarchy.rest_pose[None])[0]
    extent = float(np.ptp(rest, axis=0).max()) if len(rest) else 0.0
    if not extent > 0:
        raise ParameterError(f"tolerance {spec}: the figure has no size at its rest pose (every joint at one "
                             "point), so a percentage of it is no length; give the tolerance in file units")
    return extent


def in_degrees(figures):
    """Compression figures (:meth:`~trackcore.compress.Compression.figures`) with the rotation errors in
    degrees, as ``max_value_error_deg`` and ``mean_value_error_deg`` (the verbs' JSON fields)."""
    out = dict(figures)
    for which in ("max", "mean"):
        if f"{which}_rotation_error_rad" in out:
            radians = out.pop(f"{which}_rotation_error_rad")
            out[f"{which}_value_error_deg"] = None if radians is None else math.degrees(radians)
    return out
