"""Motions the ecosystem tests share: a short walk of the built-in humanoid, made once per session."""

import functools

from trackcore.figure import humanoid
from trackcore.generator import create
from trackcore.sequence import Motion, record


@functools.lru_cache(maxsize=4)
def humanoid_walk(duration=1.0, rate=50.0):
    """The walking generator on the humanoid, recorded (value and velocity keys at every frame)."""
    figure = humanoid()
    sequence = record(create("walking", figure, {}), duration, rate)
    return Motion(figure, sequence, source="walking", meta={"frame_time": 1.0 / rate})
