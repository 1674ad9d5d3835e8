"""`track positions`: world positions of every joint, frame by frame."""

import sys

import numpy as np

from trackcore import kinematics
from trackcore.hierarchy import NodeType
from trackcore.sequence import dof_values
from trackcore.commands._common import add_scale, frame_range, positive, print_json, read_motion

VERB = "positions"
HELP = "print the world position of every joint at every frame (file units)"
EXAMPLE = "track positions walk.bvh --frames 0:10 --json"


def add_arguments(parser):
    parser.add_argument("file", help="a .bvh or .trk file")
    parser.add_argument("--frames", metavar="A:B", help="frames A (included) to B (excluded)")
    parser.add_argument("--rate", type=positive, metavar="HZ", help="resample at this rate (default: nominal)")
    output = parser.add_mutually_exclusive_group()
    output.add_argument("--json", action="store_true", help="JSON: joints, frames, times, positions")
    output.add_argument("--csv", action="store_true", help="CSV: one row per frame (the default)")
    parser.add_argument("--sites", action="store_true",
                        help="also the named sites: end sites (<joint>.end) and the figure's own (l_heel, head_top)")
    add_scale(parser)


def joint_positions(motion, rate=None, frames=None):
    """(frame numbers, times, positions (F, J, 3)) of every joint, sampled at ``rate``."""
    h, seq = motion.hierarchy, motion.sequence
    times = seq.frame_times(rate)
    numbers = frame_range(frames, times.size)
    times = times[numbers]
    return numbers, times, kinematics.positions(h, dof_values(h, seq, times))


def site_nodes(hierarchy):
    """Node indices of the named sites: NEUTRAL nodes outside every joint (end sites, effectors)."""
    grouped = {i for g in hierarchy.groups for i in g.nodes}
    return [i for i in range(len(hierarchy)) if i not in grouped and hierarchy.type[i] == NodeType.NEUTRAL]


def run(args):
    motion = read_motion(args.file, args.scale)
    numbers, times, positions = joint_positions(motion, args.rate, args.frames)
    joints = motion.hierarchy.joint_names
    sites = site_nodes(motion.hierarchy) if args.sites else []
    site_names = [motion.hierarchy.nodes[i].name for i in sites]
    at_sites = kinematics.positions(motion.hierarchy, dof_values(motion.hierarchy, motion.sequence, times), sites) \
        if sites else np.zeros((len(times), 0, 3))
    if args.json:
        print_json({"joints": joints, "frames": numbers, "times": times, "positions": positions,
                    **({"sites": site_names, "site_positions": at_sites} if args.sites else {})})
        return 0
    positions = np.concatenate([positions, at_sites], axis=1)
    header = ["frame", "time"] + [f"{j}.{axis}" for j in joints + site_names for axis in "xyz"]
    sys.stdout.write(",".join(header) + "\n")
    table = np.column_stack([numbers, times, positions.reshape(len(numbers), -1)])
    np.savetxt(sys.stdout, table, fmt=["%d", "%.9g"] + ["%.9g"] * (table.shape[1] - 2), delimiter=",")
    return 0
