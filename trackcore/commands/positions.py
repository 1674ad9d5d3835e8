"""`track positions`: world positions of every joint, frame by frame."""

import sys

import numpy as np

from trackcore import kinematics
from trackcore.commands._common import (add_json, add_scale, check_sampling, frame_range, length_units, positive,
                                        print_json, read_motion)
from trackcore.formats.budget import NODE_BYTES, check_fits
from trackcore.formats.bvh import number_format
from trackcore.formats.csv import header
from trackcore.hierarchy import NodeType
from trackcore.sequence import dof_values

VERB = "positions"
HELP = "print the world position of every joint at every frame (file units)"
EXAMPLE = "track positions walk.bvh --frames 0:10 --json"


def add_arguments(parser):
    parser.add_argument("input", help="a .bvh or .trk file")
    parser.add_argument("--frames", metavar="A:B", help="frames A (included) to B (excluded)")
    parser.add_argument("--rate", type=positive, metavar="HZ", help="resample at this rate (default: nominal)")
    output = parser.add_mutually_exclusive_group()
    add_json(output, "JSON: joints, frames, frame_numbers, times_s, positions, units")
    output.add_argument("--csv", action="store_true", help="CSV: one row per frame (the default)")
    parser.add_argument("--sites", action="store_true",
                        help="also the named sites: end sites (<joint>.end) and the figure's own (l_heel, head_top)")
    add_scale(parser)


def joint_positions(motion, rate=None, frames=None):
    """(frame numbers, times, positions (F, J, 3)) of every joint, sampled at ``rate``."""
    h, seq = motion.hierarchy, motion.sequence
    check_sampling(seq, rate, NODE_BYTES * len(h))
    times = seq.frame_times(rate)
    numbers = frame_range(frames, times.size)
    times = times[numbers]
    check_fits(times.size, NODE_BYTES * len(h), "positions")
    return numbers, times, kinematics.positions(h, dof_values(h, seq, times))


def site_nodes(hierarchy):
    """Node indices of the named sites: NEUTRAL nodes outside every joint (end sites, effectors)."""
    grouped = {i for g in hierarchy.groups for i in g.nodes}
    return [i for i in range(len(hierarchy)) if i not in grouped and hierarchy.type[i] == NodeType.NEUTRAL]


def run(args):
    motion = read_motion(args.input, args.scale)
    h = motion.hierarchy
    numbers, times, positions = joint_positions(motion, args.rate, args.frames)
    joints = h.joint_names
    sites = site_nodes(h) if args.sites else []
    site_names = [h.nodes[i].name for i in sites]
    at_sites = kinematics.positions(h, dof_values(h, motion.sequence, times), sites) if sites \
        else np.zeros((len(times), 0, 3))
    if args.json:
        print_json({"input": args.input, "joints": joints, "frames": int(numbers.size), "frame_numbers": numbers,
                    "times_s": times, "positions": positions, "units": length_units(h),
                    **({"sites": site_names, "site_positions": at_sites} if args.sites else {})})
        return 0
    positions = np.concatenate([positions, at_sites], axis=1)
    sys.stdout.write(header(["frame", "time"] + [f"{j}.{axis}" for j in joints + site_names for axis in "xyz"]))
    number = number_format(None, ",")
    for frame, t, row in zip(numbers.tolist(), times.tolist(), positions.reshape(len(numbers), -1).tolist()):
        sys.stdout.write(f"{frame},{number([t, *row])}\r\n")
    return 0
