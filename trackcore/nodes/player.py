"""The player node: a motion file's skeleton, then its frames in real time at the file's rate.

Frame ``n`` is due at ``start + n / (rate * speed)`` on the monotonic clock, so a long
loop never drifts; a late frame is sent at once, never skipped. ``n`` keeps counting
across loops and ``t`` keeps increasing, so a recorder sees one continuous take.
"""

import time

import numpy as np

from trackcore.bus import messages
from trackcore.sequence import dof_values


def skeleton_of(motion, figure):
    """The skeleton fields of a motion's hierarchy under the name ``figure``."""
    return messages.skeleton(figure, motion.hierarchy, motion.sequence.rate or 0.0)


CHUNK_FRAMES = 4096  # frames sampled at a time while playing: a long take needs no second copy of itself


def frames(motion, times=None):
    """(times, values, velocities, keyed) at ``times`` (default: the motion's nominal rate), in its
    hierarchy's DOF order.

    DOFs without a track hold their rest value; ``keyed`` (F, D) is 1 where a DOF's track
    has a key at that frame's instant (within 0.5 ms).
    """
    sequence, hierarchy = motion.sequence, motion.hierarchy
    times = sequence.frame_times() if times is None else times
    values = dof_values(hierarchy, sequence, times)
    velocities = dof_values(hierarchy, sequence, times, derivative=True)
    keyed = np.zeros(values.shape, dtype=np.uint8)
    flags = {}  # tracks share index arrays (every one of a file's frames): flagged once per array
    for j, name in enumerate(hierarchy.dofs):
        if name in sequence.channels and len(times):
            index = sequence.channels[name].index
            if id(index) not in flags:
                key_times = sequence.times if index.size == sequence.times.size else sequence.times[index]
                flags[id(index)] = _keyed_at(key_times, times)
            keyed[:, j] = flags[id(index)]
    return times, values, velocities, keyed


def _keyed_at(key_times, times, tolerance=5e-4):
    if not len(key_times):
        return np.zeros(len(times), dtype=bool)
    right = np.searchsorted(key_times, times).clip(0, len(key_times) - 1)
    left = (right - 1).clip(0)
    return np.minimum(np.abs(key_times[left] - times), np.abs(key_times[right] - times)) <= tolerance


def play(motion, publisher, figure, *, loop=False, speed=1.0, stopped=lambda: False, progress=None):
    """Publish ``motion`` as ``figure`` until it ends (or for ever with ``loop``); return frames sent."""
    times = motion.sequence.frame_times()
    count = len(times)
    rate = motion.sequence.rate or (1.0 / (times[1] - times[0]) if count > 1 else 1.0)
    cycle = (times[-1] - times[0]) + 1.0 / rate if count else 0.0
    skeleton = skeleton_of(motion, figure)
    publisher.send(f"skeleton/{figure}", skeleton, retain=True)
    topic, period = f"frame/{figure}", 1.0 / (rate * speed)
    start, n, first = time.monotonic(), 0, None
    while count and (loop or n < count) and not stopped():
        delay = start + n * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        i, lap = n % count, n // count
        if i - i % CHUNK_FRAMES != first:  # a looped take of one chunk is sampled once, not every lap
            first = i - i % CHUNK_FRAMES
            _, values, velocities, keyed = frames(motion, times[first:first + CHUNK_FRAMES])
        k = i - first
        publisher.send(topic, messages.frame(figure, skeleton["layout"], n, times[i] + lap * cycle,
                                             values[k], velocities[k], keyed[k]))
        publisher.beat("playing", frame=n)
        if progress:
            progress(n, count)
        n += 1
    return n
