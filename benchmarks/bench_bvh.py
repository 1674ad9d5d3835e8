"""Load cmu_01_01.bvh and compute every joint's world position at every frame.

Compared, in the same run, with bvhio 1.5.4 doing the same work, and with the time numpy
alone takes to parse the file's motion numbers (the practical floor).
"""

import sys
from pathlib import Path

import numpy as np

from _timing import interleaved, report
from trackcore import kinematics
from trackcore.formats import bvh

FILE = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh" / "cmu_01_01.bvh"


def ours():
    motion = bvh.read(FILE)
    return kinematics.positions(motion.hierarchy, motion.sequence.frames()[1])


def numpy_floor():
    text = FILE.read_text()
    motion_text = text[text.index("Frame Time"):].split("\n", 1)[1]
    return np.array(motion_text.split(), float)


def with_bvhio():
    import bvhio
    root = bvhio.readAsHierarchy(str(FILE))
    joints = [joint for joint, _, _ in root.layout()]
    frames = len(root.Keyframes)
    out = np.empty((frames, len(joints), 3))
    for frame in range(frames):
        root.loadPose(frame)
        for j, joint in enumerate(joints):
            out[frame, j] = tuple(joint.PositionWorld)
    return out


def main():
    try:
        import bvhio  # noqa: F401  (the reference implementation; `pip install -e '.[bench]'`)
    except ImportError:
        print("bvhio is not installed: pip install -e '.[bench]'", file=sys.stderr)
        return False
    positions = ours()
    reference = with_bvhio()
    height = np.ptp(positions[..., 1], axis=1).max()
    difference = np.abs(positions - reference).max()
    print(f"bvh: {FILE.name}, {positions.shape[0]} frames x {positions.shape[1]} joints; "
          f"max difference to bvhio {difference:.2e} ({difference / height:.1e} of the height; bvhio computes in float32)")
    fast = interleaved({"ours": ours, "floor": numpy_floor}, repeat=7)
    slow = interleaved({"bvhio": with_bvhio}, repeat=2)
    print(f"  trackcore {fast['ours'] * 1e3:.1f} ms, numpy parse alone {fast['floor'] * 1e3:.1f} ms, "
          f"bvhio {slow['bvhio'] * 1e3:.0f} ms")
    speed = report("bvh load + positions, speed vs bvhio", slow["bvhio"] / fast["ours"], 30)
    floor = report("bvh load + positions, time vs numpy parse", fast["ours"] / fast["floor"], 3,
                   higher_is_better=False)
    return speed and floor


if __name__ == "__main__":
    raise SystemExit(0 if main() else 1)
