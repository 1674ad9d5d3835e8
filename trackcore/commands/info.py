"""`track info`: what a motion file holds."""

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
            "units": h.units, "tracks": tracks}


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
    return 0
