"""`track demo`: the built-in humanoid doing a key-framed reach and wave, as BVH and .trk."""

from pathlib import Path

import numpy as np

from trackcore import formats
from trackcore.figure import humanoid
from trackcore.sequence import Motion, Sequence
from trackcore.track import Track

VERB = "demo"
HELP = "write the built-in humanoid doing a key-framed reach and wave into ./track-demo/"
EXAMPLE = "track demo --out ./track-demo"

# key poses: DOF -> [(time s, degrees), ...]
REACH_AND_WAVE = {
    "r_shoulder.flexion": [(0, 0), (1, 80), (2, 80), (2.6, 20), (5.5, 20), (6.2, 0)],
    "r_elbow.flexion": [(0, 5), (1, 20), (2, 20), (2.6, 60), (5.5, 60), (6.2, 5)],
    "r_shoulder.abduction": [(0, 0), (2, 0), (2.6, 150), (5.5, 150), (6.2, 0)],
    "r_wrist.flexion": [(0, 0), (2.6, 0)] + [(2.9 + 0.5 * k, 35 if k % 2 else -35) for k in range(6)]
                       + [(6.2, 0)],
    "thorax.torsion": [(0, 0), (1, -12), (2, -12), (2.6, 0), (6.2, 0)],
    "head.lateral": [(0, 0), (2.6, 0), (3.4, 8), (5.5, 8), (6.2, 0)],
    "l_shoulder.abduction": [(0, 0), (1, 6), (6.2, 0)],
}


def reach_and_wave(rate=100.0):
    """The demo motion: a Motion of the humanoid, sampled at ``rate``."""
    figure = humanoid()
    tracks = {dof: Track([t for t, _ in keys], np.radians([v for _, v in keys]), modes="clamped")
              for dof, keys in REACH_AND_WAVE.items()}
    keyed = Sequence.from_tracks(tracks, rate=rate)
    times = keyed.frame_times(rate)
    values = np.zeros((times.size, len(figure.dofs)))
    values[:, figure.dof_index(list(tracks))] = keyed.sample(times, list(tracks))
    sampled = Sequence.from_frames(times, figure.dofs, values, rate=rate)
    return Motion(figure, sampled, meta={"frame_time": 1.0 / rate})


def add_arguments(parser):
    parser.add_argument("--out", default="track-demo", help="output folder (default: ./track-demo)")


def run(args):
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    motion = reach_and_wave()
    for name in ("reach_wave.bvh", "reach_wave.trk"):
        formats.write(out / name, motion)
        print(f"wrote {out / name}")
    return 0
