"""`track compress FOLDER` on a Dask distributed cluster of this machine: the speed-up with the number of
workers (one process each), measured in the same run against one worker.

The library is what a user's is like: more files than workers, of mixed lengths, tens of seconds of work
in all on a busy machine (13 s on one local process at a load of 6 here, 23 to 46 s on one Dask worker at
loads of 5 to 16): cmu_01_01.bvh (23 s of motion at 120 Hz) copied 12 times, 6 takes of one minute (its
rows repeated) and the other shared files 3 times each, 30 files. Rounds are interleaved
(each round runs every worker count in turn) and each count's best round is kept: the machine is shared.
"""

import os
import shutil
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

from _timing import report

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh"
SMALL = ["walk01_zxy.bvh", "mocapbank_19joint_crlf.bvh", "cmu_mixed_line_endings.bvh", "sinusoidal_4joint.bvh"]
TAKES, SMALL_COPIES, LONG_TAKES, LONG_S, RATE = 12, 3, 6, 60, 120
ROUNDS = 3


def write_long_take(path, frames):
    """cmu_01_01.bvh's hierarchy and ``frames`` frames of its MOTION rows, repeated."""
    head, motion = (DATA / "cmu_01_01.bvh").read_text().replace("\r\n", "\n").split("\nMOTION\n", 1)
    rows = [row for row in motion.split("\n")[2:] if row.strip()]
    body = "\n".join((rows * (frames // len(rows) + 1))[:frames])
    path.write_text(f"{head}\nMOTION\nFrames: {frames}\nFrame Time: {1 / RATE:.9f}\n{body}\n")


def make_library(root):
    """The library's folders: one per session, as a capture studio's are; the number of files."""
    count = 0
    for copy in range(TAKES):
        folder = root / f"session{copy % 4}"
        folder.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(DATA / "cmu_01_01.bvh", folder / f"cmu_01_01_take{copy}.bvh")
        count += 1
    for copy in range(SMALL_COPIES):
        for name in SMALL:
            shutil.copyfile(DATA / name, root / f"session{copy}" / f"{Path(name).stem}_{copy}.bvh")
            count += 1
    (root / "long").mkdir()
    for k in range(LONG_TAKES):
        write_long_take(root / "long" / f"minute{k}.bvh", LONG_S * RATE)
        count += 1
    return count


def timed_run(library, out, workers):
    """Seconds for the whole folder on a fresh cluster of ``workers`` processes (start-up not counted)."""
    from distributed import Client, LocalCluster

    from trackcore.commands.compress import compress_file
    from trackcore.display import resolve_tolerance
    from trackcore.library import run_library

    job = partial(compress_file, bound=partial(resolve_tolerance, spec="1%", metric="position"))
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, \
            Client(cluster, set_as_default=False) as client:
        client.wait_for_workers(workers)
        client.run(__import__, "trackcore.compress")  # every worker has imported the tools before the clock
        started = time.perf_counter()
        results = run_library(job, library, out, ".trk", scheduler=cluster.scheduler_address)
        elapsed = time.perf_counter() - started
    assert all(r.status == "ok" for r in results), [r.error for r in results if r.status != "ok"]
    shutil.rmtree(out)
    return elapsed


def main():
    try:
        import distributed  # noqa: F401  (`pip install -e '.[cluster]'`)
    except ImportError:
        print("dask distributed is not installed: pip install -e '.[cluster]'", file=sys.stderr)
        return False
    counts = sorted({1, 2, os.cpu_count() or 1})
    with tempfile.TemporaryDirectory() as scratch:
        library = Path(scratch) / "library"
        files = make_library(library)
        size = sum(p.stat().st_size for p in library.rglob("*.bvh"))
        rounds = {n: [] for n in counts}
        for round_ in range(ROUNDS):  # interleaved rounds: machine noise hits every count alike
            for n in (counts if round_ % 2 == 0 else counts[::-1]):
                rounds[n].append(timed_run(library, Path(scratch) / f"out{round_}-{n}", n))
    best = {n: min(times) for n, times in rounds.items()}
    print(f"cluster: {files} files ({size / 2**20:.0f} MiB of BVH) compressed (1% of the body height) on "
          f"{os.cpu_count()} cores, best of {ROUNDS} interleaved rounds")
    for n in counts:
        print(f"  {n} worker{'s' if n > 1 else ' '}: {best[n]:6.2f} s (rounds: "
              + ", ".join(f"{t:.2f}" for t in rounds[n]) + f"), {best[1] / best[n]:.2f}x the speed of one")
    return report("cluster compress of a folder, 2 workers vs 1", best[1] / best[2], 1.2)


if __name__ == "__main__":
    raise SystemExit(0 if main() else 1)
