"""`track compress FOLDER` on a Dask distributed cluster of this machine: the speed-up with the number of
workers (one process each), measured in the same run against one worker.

The library is the shared BVH files, each copied several times, so there are more files than workers.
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
FILES = ["walk01_zxy.bvh", "mocapbank_19joint_crlf.bvh", "cmu_mixed_line_endings.bvh", "sinusoidal_4joint.bvh"]
COPIES = 4


def make_library(root):
    for copy in range(COPIES):
        folder = root / f"take{copy}"
        folder.mkdir(parents=True)
        for name in FILES:
            shutil.copyfile(DATA / name, folder / name)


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
    return elapsed


def main():
    try:
        import distributed  # noqa: F401  (`pip install -e '.[cluster]'`)
    except ImportError:
        print("dask distributed is not installed: pip install -e '.[cluster]'", file=sys.stderr)
        return False
    counts = sorted({1, 2, os.cpu_count() or 1, 2 * (os.cpu_count() or 1)})
    with tempfile.TemporaryDirectory() as scratch:
        library = Path(scratch) / "library"
        make_library(library)
        best = {n: float("inf") for n in counts}
        for round_ in range(2):  # interleaved rounds: machine noise hits every count alike
            for n in counts:
                best[n] = min(best[n], timed_run(library, Path(scratch) / f"out{round_}-{n}", n))
    files = COPIES * len(FILES)
    print(f"cluster: {files} files compressed (1% of the body height) on {os.cpu_count()} cores; "
          + ", ".join(f"{n} worker{'s' if n > 1 else ''} {best[n]:.2f} s" for n in counts))
    for n in counts[1:]:
        print(f"  {n} workers: {best[1] / best[n]:.2f}x the speed of one")
    return report("cluster compress of a folder, 2 workers vs 1", best[1] / best[2], 1.2)


if __name__ == "__main__":
    raise SystemExit(0 if main() else 1)
