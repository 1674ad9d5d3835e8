"""Wide figures: `track info`, `edit`, `compress` and `convert` of a 2-frame BVH file of 1,000, 5,000 and
20,000 joints, measured in the same run, in this process (trackcore.cli.main, the file read each time).

Bars: at 20,000 joints each verb within 5 s, and the cost per joint at 20,000 within 1.5x of that at
1,000 (linear in joints).
"""

import contextlib
import io
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _timing import report
from trackcore.cli import main as track

SIZES = (1000, 5000, 20000)
SECONDS_BAR, PER_JOINT_BAR = 5.0, 1.5


def write_figure(path, joints, frames=2, seed=0):
    """A BVH file of ``joints`` joints, each with up to four children (a root with 6 channels, the others
    with 3 rotations, End Sites on the leaves) and ``frames`` frames of random angles."""
    rng = np.random.default_rng(seed)
    children = [[] for _ in range(joints)]
    for node in range(1, joints):
        children[(node - 1) // 4].append(node)
    lines = ["HIERARCHY"]
    stack = [(0, 0, False)]
    while stack:  # depth first, as BVH nests them
        node, depth, closing = stack.pop()
        pad = "  " * depth
        if closing:
            lines.append(f"{pad}}}")
            continue
        x, y, z = rng.uniform(-1, 1), rng.uniform(1, 2), rng.uniform(-1, 1)
        channels = "6 Xposition Yposition Zposition" if node == 0 else "3"
        lines += [f"{pad}{'ROOT' if node == 0 else 'JOINT'} J{node}", f"{pad}{{",
                  f"{pad}  OFFSET {x:.3f} {y:.3f} {z:.3f}", f"{pad}  CHANNELS {channels} Zrotation Xrotation Yrotation"]
        if not children[node]:
            lines += [f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET 0 1 0", f"{pad}  }}"]
        stack.append((node, depth, True))
        stack.extend((child, depth + 1, False) for child in reversed(children[node]))
    lines += ["MOTION", f"Frames: {frames}", "Frame Time: 0.0333333"]
    lines += [" ".join(f"{v:.4f}" for v in rng.uniform(-30, 30, 3 * joints + 3)) for _ in range(frames)]
    path.write_text("\n".join(lines) + "\n")


def verbs(source, scratch):
    return {"info": ["info", source],
            "edit": ["edit", source, scratch / "edited.bvh", "--at", "0", "--dofs", "J0.Yrotation", "--value", "10"],
            "compress": ["compress", source, scratch / "small.trk"],
            "convert": ["convert", source, scratch / "converted.trk"]}


def timed(argv):
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        started = time.perf_counter()
        code = track([str(a) for a in argv])
        elapsed = time.perf_counter() - started
    assert code == 0, argv
    return elapsed


def main():
    seconds = {}
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        for joints in SIZES:
            write_figure(scratch / f"wide{joints}.bvh", joints)
        timed(["info", scratch / f"wide{SIZES[0]}.bvh"])  # the modules imported before the clock
        for _ in range(2):  # best of two interleaved rounds
            for joints in SIZES:
                for verb, argv in verbs(scratch / f"wide{joints}.bvh", scratch).items():
                    seconds[verb, joints] = min(seconds.get((verb, joints), float("inf")), timed(argv))
    print("wide figures (2 frames): seconds per verb at " + ", ".join(f"{j} joints" for j in SIZES))
    results = []
    small, large = SIZES[0], SIZES[-1]
    for verb in ("info", "edit", "compress", "convert"):
        print(f"  {verb:<9}" + "".join(f" {seconds[verb, j]:8.3f} s" for j in SIZES)
              + f"   per joint: {seconds[verb, large] / large * 1e6:.0f} us at {large}, "
                f"{seconds[verb, small] / small * 1e6:.0f} us at {small}")
        results.append(report(f"wide {verb}: seconds at {large} joints vs the 5 s bar",
                              seconds[verb, large] / SECONDS_BAR, 1.0, higher_is_better=False))
        results.append(report(f"wide {verb}: cost per joint, {large} vs {small} joints",
                              (seconds[verb, large] / large) / (seconds[verb, small] / small), PER_JOINT_BAR,
                              higher_is_better=False))
    return all(results)


if __name__ == "__main__":
    raise SystemExit(0 if main() else 1)
