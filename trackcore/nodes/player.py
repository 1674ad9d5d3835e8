"""The player node: a motion file's skeleton, then its frames in real time at the file's rate.

Frame ``n`` is due at ``start + n / (rate * speed)`` on the monotonic clock, so a long
loop never drifts; a late frame is sent at once, never skipped. ``n`` keeps counting
across loops and ``t`` keeps increasing, so a recorder sees one continuous take.
"""

import time

from trackcore.bus import messages


def skeleton_of(motion, figure):
    """The skeleton fields of a motion's hierarchy under the name ``figure``."""
    return messages.skeleton(figure, motion.hierarchy, motion.sequence.rate or 0.0)


def play(motion, publisher, figure, *, loop=False, speed=1.0, stopped=lambda: False, progress=None):
    """Publish ``motion`` as ``figure`` until it ends (or for ever with ``loop``); return frames sent."""
    sequence = motion.sequence
    times, values = sequence.frames()
    velocities = sequence.sample(times, derivative=True)
    count = len(times)
    rate = sequence.rate or (1.0 / (times[1] - times[0]) if count > 1 else 1.0)
    cycle = (times[-1] - times[0]) + 1.0 / rate if count else 0.0
    skeleton = skeleton_of(motion, figure)
    publisher.send(f"skeleton/{figure}", skeleton, retain=True)
    topic, period = f"frame/{figure}", 1.0 / (rate * speed)
    start, n = time.monotonic(), 0
    while count and (loop or n < count) and not stopped():
        delay = start + n * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        i, lap = n % count, n // count
        publisher.send(topic, messages.frame(figure, skeleton["layout"], n, times[i] + lap * cycle,
                                             values[i], velocities[i]))
        publisher.beat("playing", frame=n)
        if progress:
            progress(n, count)
        n += 1
    return n
