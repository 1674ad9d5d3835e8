"""Load BVH files and compute every joint's world position at every frame.

Compared, in the same run and in interleaved rounds, with pybvh 0.9 doing the same work (on
cmu_01_01.bvh, and on every shared file pybvh reads, together), with numpy.loadtxt parsing
the motion numbers alone (numpy's C parser: the practical floor), and with bvhio 1.5.4.
"""

import sys
from pathlib import Path

import numpy as np

from _timing import interleaved, report
from trackcore import kinematics
from trackcore.formats import bvh

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh"
MAIN = DATA / "cmu_01_01.bvh"


def ours(path):
    motion = bvh.read(path)
    return kinematics.positions(motion.hierarchy, motion.sequence.frames()[1])


def with_pybvh(path):
    import pybvh
    return pybvh.read_bvh_file(path, warn_on_world_up_disagreement=False).joint_positions()


def header_lines(path):
    """How many lines precede the first MOTION row (the ``skiprows`` of numpy.loadtxt)."""
    text = path.read_text(errors="replace").replace("\r\n", "\n")
    frame_time = text.index("Frame Time")
    return text.count("\n", 0, frame_time) + 1


def loadtxt_floor(path, skip):
    return np.loadtxt(path, skiprows=skip, ndmin=2)


def with_bvhio(path):
    import bvhio
    root = bvhio.readAsHierarchy(str(path))
    joints = [joint for joint, _, _ in root.layout()]
    frames = len(root.Keyframes)
    out = np.empty((frames, len(joints), 3))
    for frame in range(frames):
        root.loadPose(frame)
        for j, joint in enumerate(joints):
            out[frame, j] = tuple(joint.PositionWorld)
    return out


def readable_by_pybvh(paths):
    """The shared files pybvh reads (it refuses a file without frames)."""
    found = []
    for path in paths:
        try:
            with_pybvh(path)
        except ValueError:
            continue
        found.append(path)
    return found


def main():
    try:
        import bvhio  # noqa: F401  (the reference implementations; `pip install -e '.[bench]'`)
        import pybvh  # noqa: F401
    except ImportError as missing:
        print(f"{missing.name} is not installed: pip install -e '.[bench]'", file=sys.stderr)
        return False
    files = readable_by_pybvh(sorted(DATA.glob("*.bvh")))
    for path in files:
        mine, theirs = ours(path), with_pybvh(path)
        height = max(np.ptp(mine[..., 1], axis=1).max(), 1.0)
        assert mine.shape == theirs.shape and np.abs(mine - theirs).max() <= 1e-9 * height, path.name
    positions, reference = ours(MAIN), with_bvhio(MAIN)
    height = np.ptp(positions[..., 1], axis=1).max()
    difference = np.abs(positions - reference).max()
    print(f"bvh: {MAIN.name}, {positions.shape[0]} frames x {positions.shape[1]} joints; "
          f"max difference to bvhio {difference:.2e} ({difference / height:.1e} of the height; bvhio computes "
          f"in float32); pybvh agrees within 1e-9 of the height on {len(files)} files")
    skips = {path: header_lines(path) for path in files}
    runs = {}
    for path in files:
        runs[("ours", path)] = lambda path=path: ours(path)
        runs[("pybvh", path)] = lambda path=path: with_pybvh(path)
        runs[("loadtxt", path)] = lambda path=path: loadtxt_floor(path, skips[path])
    best = interleaved(runs, repeat=15)
    slow = interleaved({"bvhio": lambda: with_bvhio(MAIN)}, repeat=2)
    total = {who: sum(best[(who, path)] for path in files) for who in ("ours", "pybvh", "loadtxt")}
    for path in files:
        print(f"  {path.name:<28} trackcore {best[('ours', path)] * 1e3:7.2f} ms, pybvh "
              f"{best[('pybvh', path)] * 1e3:7.2f} ms, numpy.loadtxt {best[('loadtxt', path)] * 1e3:7.2f} ms")
    print(f"  {'together':<28} trackcore {total['ours'] * 1e3:7.2f} ms, pybvh {total['pybvh'] * 1e3:7.2f} ms, "
          f"numpy.loadtxt {total['loadtxt'] * 1e3:7.2f} ms; bvhio on {MAIN.name} {slow['bvhio'] * 1e3:.0f} ms")
    print(f"  (all {len(files)} files: time vs numpy.loadtxt {total['ours'] / total['loadtxt']:.2f}x, "
          "for information: the bar below is on cmu_01_01.bvh, the issue's figure)")
    results = [
        report(f"bvh load + positions on {MAIN.name}, speed vs pybvh 0.9",
               best[("pybvh", MAIN)] / best[("ours", MAIN)], 1.5),
        report(f"bvh load + positions on the {len(files)} files pybvh reads, together, speed vs pybvh 0.9",
               total["pybvh"] / total["ours"], 1.5),
        report(f"bvh load + positions on {MAIN.name}, time vs numpy.loadtxt of its motion numbers",
               best[("ours", MAIN)] / best[("loadtxt", MAIN)], 1.3, higher_is_better=False),
        report(f"bvh load + positions on {MAIN.name}, speed vs bvhio", slow["bvhio"] / best[("ours", MAIN)], 30),
    ]
    return all(results)


if __name__ == "__main__":
    raise SystemExit(0 if main() else 1)
