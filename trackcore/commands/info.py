"""`track info`: what a motion file holds."""

import numpy as np

from trackcore.commands._common import add_json, add_scale, length_units, print_json, read_motion

VERB = "info"
HELP = "show the figure, joints, sites, DOFs, frames, start, end, frame time, rate and keys of a motion file"
EXAMPLE = "track info walk.bvh --json --keys"


def add_arguments(parser):
    parser.add_argument("input", help="a .bvh or .trk file")
    add_json(parser, "machine-readable output")
    parser.add_argument("--keys", action="store_true", help="with --json: every track's key times, values, slopes")
    add_scale(parser)


def frame_time(motion):
    """Seconds per frame: the file's own (BVH), else one over the nominal rate (None without a rate)."""
    if motion.meta.get("frame_time"):
        return float(motion.meta["frame_time"])
    return 1.0 / motion.sequence.rate if motion.sequence.rate else None


def describe(motion, path, keys=False):
    """The info record of a motion (the JSON contract of `track info --json`)."""
    h, seq = motion.hierarchy, motion.sequence
    tracks = {}
    for name, ch in seq.channels.items():
        item = {"keys": int(ch.index.size)}
        if keys:
            item.update(t=seq.times[ch.index], v=ch.values, s=ch.slopes)
        tracks[name] = item
    return {"input": str(path), "figure": h.name, "joints": h.joint_names, "dofs": list(h.dofs),
            "frames": int(seq.frame_times().size), "rate_hz": seq.rate, "frame_time_s": frame_time(motion),
            "start_s": seq.start, "end_s": seq.end, "duration_s": seq.duration, "units": length_units(h, "rad" if keys else None),
            "tracks": tracks, "sites": sites(motion), "takes": takes(motion)}


def takes(motion):
    """Every take the file holds (the sequence every verb works on first, then a .trk's or glTF's others)."""
    return [{"name": take.meta.get("name"), "frames": int(take.frame_times().size), "start_s": take.start,
             "end_s": take.end} for take in (motion.sequence, *motion.extra_sequences)]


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
    motion = read_motion(args.input, args.scale)
    info = describe(motion, args.input, args.keys)
    if args.json:
        print_json(info)
        return 0
    keys = sum(t["keys"] for t in info["tracks"].values())
    timing = f"frame time {info['frame_time_s']:.9g} s ({info['rate_hz']:.6g} Hz)" if info["rate_hz"] \
        else "no nominal rate"
    print(f"{args.input}: figure {info['figure']!r}")
    print(f"  {len(info['joints'])} joints, {len(info['dofs'])} DOFs, "
          f"units: {info['units']['length'] or 'not declared'}")
    print(f"  {info['frames']} frames from {info['start_s']:.6g} s to {info['end_s']:.6g} s "
          f"({info['duration_s']:.6g} s), {timing}")
    print(f"  {len(info['tracks'])} tracks, {keys} keys (mean {keys / max(len(info['tracks']), 1):.1f} per track)")
    if len(info["takes"]) > 1:
        listed = ", ".join(f"{t['name'] or k + 1} ({t['start_s']:.6g}..{t['end_s']:.6g} s)"
                           for k, t in enumerate(info["takes"]))
        print(f"  {len(info['takes'])} takes: {listed}; the verbs work on the first")
    dofs = set(info["dofs"])
    extra = [n for n in info["tracks"] if n not in dofs]
    if extra:
        print(f"  scalar tracks: {', '.join(extra)}")
    if info["sites"]:
        print(f"  {len(info['sites'])} sites (position at the first frame):")
        for site in info["sites"]:
            x, y, z = site["position"]
            print(f"    {site['name']} on {site['joint']}: {x:.4g} {y:.4g} {z:.4g}")
    return 0
