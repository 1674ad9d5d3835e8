"""`track render`: pictures of a motion without a browser: a PNG pose, a GIF or an MP4."""

VERB = "render"
HELP = ("draw a motion's skeleton (and a skinned mesh) into a PNG (one pose), GIF or MP4, without a browser; "
        "the camera looks from the figure's side, its front, or orbits it once")
EXAMPLE = "track render walk.bvh --out walk.gif --frames 0:120 --size 480x360 --camera side"
GIF_MAX_FPS = 50  # a GIF frame delay is whole hundredths of a second, and browsers play 2 at the least


def size(text):
    """argparse type: WIDTHxHEIGHT in pixels, 16 to 4096 each."""
    width, _, height = text.lower().partition("x")
    width, height = int(width), int(height)
    if not (16 <= width <= 4096 and 16 <= height <= 4096):
        raise ValueError(text)
    return width, height


def add_arguments(parser):
    from trackcore.commands._common import add_scale, positive
    from trackcore.render import CAMERAS

    parser.add_argument("file", help="a motion file")
    parser.add_argument("--out", required=True, help="the picture: .png (one pose), .gif or .mp4 (written atomically)")
    parser.add_argument("--frames", metavar="A:B",
                        help="the motion's frames A (included) to B (excluded); for .png, frame A (default: all, 0)")
    parser.add_argument("--size", type=size, default=(640, 480), metavar="WxH", help="pixels (default 640x480)")
    parser.add_argument("--camera", choices=CAMERAS, default="side",
                        help="side: from the figure's right (default); front; orbit: once round it")
    parser.add_argument("--fps", type=positive, default=25.0, help=f"frames per second of a GIF (at most {GIF_MAX_FPS}) or MP4 (default 25)")
    parser.add_argument("--mesh", metavar="capsule|FILE.obj", help="draw a mesh skinned as `track deform` does")
    parser.add_argument("--json", action="store_true", help="print what was written as JSON")
    add_scale(parser)


def run(args):
    from pathlib import Path

    from trackcore.commands._common import check_output, frame_range, print_json, read_motion
    from trackcore.commands.convert import bound_mesh
    from trackcore.errors import ParameterError
    from trackcore.formats.budget import NODE_BYTES
    from trackcore.nodes.lifecycle import status
    from trackcore.render import render, sample_times

    check_output(args.out, [args.file] + ([args.mesh] if args.mesh and args.mesh != "capsule" else []), None)
    suffix = Path(args.out).suffix.lower()
    if suffix == ".mp4" and (args.size[0] % 2 or args.size[1] % 2):
        raise ParameterError(f"--size {args.size[0]}x{args.size[1]}: MP4 needs an even width and height")
    if suffix == ".gif" and args.fps > GIF_MAX_FPS:
        raise ParameterError(f"--fps {args.fps:g}: a GIF plays at most {GIF_MAX_FPS} frames a second (browsers "
                             "slow shorter frame delays down to 10 a second); write .mp4 for more")
    motion = read_motion(args.file, args.scale)
    frames = frame_range(args.frames, motion.sequence.frame_times().size) if args.frames else None
    skin = bound_mesh(motion.hierarchy, args.mesh) if args.mesh else None
    vertices = len(skin.vertices) if skin is not None else 0
    times = sample_times(motion.sequence, args.fps, frames, NODE_BYTES * len(motion.hierarchy) + 48 * vertices)

    def progress(done, total):
        bar = "#" * (30 * done // total)
        status(f"render [{bar:<30}] {done}/{total}", "\r" if done < total else "\n")

    count = render(motion, args.out, times, args.size, args.camera, skin, args.fps, None if args.json else progress)
    if args.json:
        print_json({"input": args.file, "output": args.out, "frames": count, "size": list(args.size),
                    "camera": args.camera, "fps": args.fps, "start_s": float(times[0]),
                    "end_s": float(times[count - 1])})
    else:
        print(f"wrote {args.out}: {count} frame{'s' if count != 1 else ''}, {args.size[0]}x{args.size[1]}")
    return 0
