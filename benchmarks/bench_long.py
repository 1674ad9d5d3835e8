"""Long takes: one hour at 120 Hz on the CMU skeleton (432,000 frames x 96 channels) against a 10-second
take, measured in the same run: load, world positions of every joint, compress and `track play`'s
publishing each cost about as much per frame (bar: within 1.5x of the 10-second take's), and the peak
memory of each step stays within 3x the float64 array of the values.

The takes are cmu_01_01.bvh's frames repeated (its header, its MOTION rows over and over). Compress works
in spans of about a thousand frames (trackcore.compress.SPAN), so its working memory is a span's.
``python bench_long.py SECONDS [STEP]`` runs a shorter long take (a quick look; the bars are judged at
3600), and only the load and STEP (positions, compress or play) when given.
"""

import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

from _timing import report

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh"
SOURCE = DATA / "cmu_01_01.bvh"
RATE = 120
SHORT_S, LONG_S = 10, 3600
PER_FRAME_BAR, MEMORY_BAR = 1.5, 3.0


def write_take(path, frames):
    """``path``: cmu_01_01.bvh's hierarchy and ``frames`` frames of its MOTION rows, repeated, at 120 Hz."""
    text = SOURCE.read_text().replace("\r\n", "\n")
    head, motion = text.split("\nMOTION\n", 1)
    rows = [row for row in motion.split("\n")[2:] if row.strip()]
    with open(path, "w") as out:
        out.write(f"{head}\nMOTION\nFrames: {frames}\nFrame Time: {1 / RATE:.9f}\n")
        whole, rest = divmod(frames, len(rows))
        block = "\n".join(rows) + "\n"
        for _ in range(whole):
            out.write(block)
        out.write("".join(row + "\n" for row in rows[:rest]))


class Discard:
    """A publisher that encodes each message as the bus's does and drops it: `track play`'s own work per
    frame without a broker's (bench_bus measures the bus)."""

    def __init__(self):
        from trackcore.bus import wire
        self.wire, self.sent = wire, 0

    def send(self, topic, fields, retain=False):
        self.wire.encode(topic, {"stamp": time.time_ns(), **fields, "v": self.wire.VERSION, "src": "bench",
                                 "seq": self.sent})
        self.sent += 1

    def beat(self, state, **fields):
        pass


def steps(path):
    """The long-take steps on the file at ``path``, each a function of the previous steps' results."""
    from trackcore import kinematics
    from trackcore.compress import compress_motion
    from trackcore.formats import bvh
    from trackcore.nodes.player import play

    def load(_):
        return bvh.read(path)

    def positions(motion):
        return kinematics.positions(motion.hierarchy, motion.sequence.frames()[1])

    def compress(motion):
        return compress_motion(motion, 0.01 * _height(motion), metric="position")

    def publish(motion):
        publisher = Discard()
        play(motion, publisher, "take", speed=1e12)
        assert publisher.sent == motion.sequence.times.size + 1
        return publisher.sent

    return {"load": load, "positions": positions, "compress": compress, "play": publish}


def _height(motion):
    from trackcore import kinematics
    rest = kinematics.positions(motion.hierarchy, motion.sequence.frames()[1][:1])[0]
    return float(rest[:, 1].max() - rest[:, 1].min())


def measure(path, memory, only=None):
    """Seconds (or, with ``memory``, peak traced bytes) of each step (or of the load and the ``only`` one)
    on the take at ``path``."""
    found, motion = {}, None
    for name, step in steps(path).items():
        if only and name not in ("load", only):
            continue
        if memory:
            tracemalloc.start()
        started = time.perf_counter()
        result = step(motion)
        found[name] = time.perf_counter() - started
        if memory:
            found[name] = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
        if name == "load":
            motion = result
        del result
    return found


def main(argv):
    long_s = float(argv[0]) if argv else LONG_S
    only = argv[1] if len(argv) > 1 else None
    lengths = {"short": int(SHORT_S * RATE), "long": int(long_s * RATE)}
    with tempfile.TemporaryDirectory() as scratch:
        paths = {k: Path(scratch) / f"{k}.bvh" for k in lengths}
        for k, path in paths.items():
            write_take(path, lengths[k])
        short = {}
        for _ in range(3):  # the short take's best of 3; the long ones once (they are 60 to 360 times longer)
            for name, seconds in measure(paths["short"], memory=False, only=only).items():
                short[name] = min(short.get(name, float("inf")), seconds)
        long = measure(paths["long"], memory=False, only=only)
        peaks = measure(paths["long"], memory=True, only=only)
    print(f"long takes: cmu_01_01.bvh's skeleton (96 channels) at {RATE} Hz, {lengths['short']} frames "
          f"({SHORT_S} s) against {lengths['long']} frames ({long_s:g} s)")
    results = []
    for name in short:
        frames = lengths["long"]
        values_bytes = frames * 96 * 8
        per_short, per_long = short[name] / lengths["short"], long[name] / frames
        print(f"  {name:<10} {per_short * 1e6:8.2f} us/frame short, {per_long * 1e6:8.2f} us/frame long "
              f"({long[name]:.1f} s), peak {peaks[name] / 2**20:7.0f} MiB (values {values_bytes / 2**20:.0f} MiB)")
        took = frames / RATE
        results.append(report(f"long take {name}: time per frame, {took:g} s vs {SHORT_S} s",
                              per_long / per_short, PER_FRAME_BAR, higher_is_better=False))
        results.append(report(f"long take {name}: peak memory vs the values array ({took:g} s)",
                              peaks[name] / values_bytes, MEMORY_BAR, higher_is_better=False))
    return all(results)


if __name__ == "__main__":
    raise SystemExit(0 if main(sys.argv[1:]) else 1)
