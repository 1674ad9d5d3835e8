"""What the glTF, USD and render tests share: the motions to export, world positions, the body height,\nthe optional extras they need."""

import importlib

import numpy as np

from conftest import require
from motions import humanoid_walk
from trackcore import formats, kinematics
from trackcore.sequence import dof_values

SHARED = ["bvhio_example.bvh", "cmu_01_01.bvh", "cmu_mixed_line_endings.bvh", "cmu_rest_1frame.bvh",
          "mocapbank_19joint_crlf.bvh", "simple_2joint.bvh", "sinusoidal_4joint.bvh", "walk01_zxy.bvh",
          "zero_frames.bvh"]
SOURCES = SHARED + ["humanoid"]


def source_motion(bvh_dir, name):
    return humanoid_walk() if name == "humanoid" else formats.read(bvh_dir / name)


def world_positions(motion, times=None):
    """World positions (F, J, 3) of the motion's joints at ``times`` (default: its frames)."""
    h = motion.hierarchy
    times = motion.sequence.frame_times() if times is None else times
    return kinematics.positions(h, dof_values(h, motion.sequence, times))


def height(positions):
    """The figure's height: its largest vertical extent over the frames (1 for a flat or empty one)."""
    return max(float(np.ptp(positions[..., 1], axis=1).max()), 1.0) if positions.size else 1.0


def needed(module, extra):
    """``module`` imported; a skip (a failure under CI) naming the extra that installs it when it is missing."""
    try:
        return importlib.import_module(module)
    except ImportError:
        require(False, f"{module} is not installed (pip install 'trackcore[{extra}]')")
