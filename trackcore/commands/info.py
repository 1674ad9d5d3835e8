"""`track info`: what a motion file holds."""

import numpy as np

from trackcore.commands._common import add_scale, print_json, read_motion

VERB = "info"
HELP = "show the figure, joints, DOFs, frames, rate and keys of a motion file"
EXAMPLE = "track info walk.bvh --json --keys"


def add_arguments(parser):
    parser.add_argument("file", help="a .bvh or .trk file")
    parser.add_argument("--json", action="store_true", help="machine-readable output")
    parser.add_argument("--keys", action="store_true", help="with --json: every track's key times, values, slopes")
    add_scale(parser)


def describe(motion, keys=False):
    """The info record of a motion (the JSON contract of `track info --json`)."""
    h, seq = motion.hierarchy, motion.sequence
    tracks = {}
    for name, ch in seq.channels.items():
        item = {"keys": int(ch.index.size)}
        if keys:
            item.update(t=seq.times[ch.index], v=ch.values, s=ch.slopes)
        tracks[name] = item
    return {"figure": h.name, "joints": h.joint_names, "dofs": list(h.dofs),
            "frames": int(seq.frame_times().size), "rate": seq.rate, "duration": seq.duration,
            "units": h.units, "tracks": tracks, "sites": sites(motion)}


def sites(motion):
    """The named sites (end sites, effectors): name, the joint they hang from, offset from it, and
    world position at the first frame (at the rest pose when there is no frame)."""
    from trackcore.commands.positions import site_nodes
    from trackcore.kinematics import positions
    from trackcore.sequence import dof_values

    h = motion.hierarchy
    nodes = site_nodes(h)
    if not nodes:
        return []
    frames = {g.frame: g.name for g in h.groups}
    first = motion.sequence.frame_times()[:1]
    pose = dof_values(h, motion.sequence, first) if first.size else np.zeros((1, len(h.dofs)))
    where = positions(h, pose, nodes)[0]
    return [{"name": h.nodes[i].name, "joint": frames.get(int(h.parent[i])), "offset": h.offset[i],
             "position": where[k]} for k, i in enumerate(nodes)]


def run(args):
    motion = read_motion(args.file, args.scale)
    info = describe(motion, args.keys)
    if args.json:
        print_json(info)
        return 0
    rate = f"{info['rate']:.6g} Hz" if info["rate"] else "no nominal rate"
    keys = sum(t["keys"] for t in info["tracks"].values())
    print(f"{args.file}: figure {info['figure']!r}")
    print(f"  {len(info['joints'])} joints, {len(info['dofs'])} DOFs, units: {info['units'] or 'not declared'}")
    print(f"  {info['frames']} frames at {rate}, {info['duration']:.3f} s")
    print(f"  {len(info['tracks'])} tracks, {keys} keys (mean {keys / max(len(info['tracks']), 1):.1f} per track)")
    extra = [n for n in info["tracks"] if n not in set(info["dofs"])]
    if extra:
        print(f"  scalar tracks: {', '.join(extra)}")
    if info["sites"]:
        print(f"  {len(info['sites'])} sites (position at the first frame):")
        for site in info["sites"]:
            x, y, z = site["position"]
            print(f"    {site['name']} on {site['joint']}: {x:.4g} {y:.4g} {z:.4g}")
    return 0
