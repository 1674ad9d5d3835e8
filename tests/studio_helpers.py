"""Motions the studio tests open: short pieces of the shared CMU clip, written to a test's folder."""

import numpy as np

from trackcore import compress, formats
from trackcore.display import resolve_tolerance
from trackcore.sequence import Motion, Sequence

CLIP = "cmu_01_01.bvh"


def short_motion(bvh_dir, frames=240):
    """The first ``frames`` frames of the CMU clip, every track keyed at every frame."""
    motion = formats.read(bvh_dir / CLIP)
    times, values = motion.sequence.frames()
    sequence = Sequence.from_frames(times[:frames], motion.sequence.names, values[:frames],
                                    rate=motion.sequence.rate)
    return Motion(motion.hierarchy, sequence, motion.source, dict(motion.meta))


def sparse_motion(bvh_dir, frames=240, tolerance="2%"):
    """The short clip compressed (position metric): few keys, well apart on screen."""
    motion = short_motion(bvh_dir, frames)
    bound = resolve_tolerance(motion.hierarchy, motion.sequence.names, tolerance, "position")
    compressed, _ = compress.compress_motion(motion, bound)
    return compressed


def write(path, motion):
    formats.write(path, motion)
    return path


def keys(sequence, name):
    """(times, values, slopes, modes) of one track."""
    ch = sequence.channels[name]
    return sequence.times[ch.index], ch.values, ch.slopes, ch.modes


def assert_same_keys(a, b):
    """Two sequences hold the same tracks on the same time base, key for key, exactly."""
    assert a.names == b.names
    assert np.array_equal(a.times, b.times)
    for name in a.names:
        for what, x, y in zip(("times", "values", "slopes", "modes"), keys(a, name), keys(b, name)):
            assert np.array_equal(x, y), f"{name} {what}: {x} != {y}"
