"""Batch work on a motion library: every .bvh and .trk below a folder, one task per file, run on the
local cores or on a Dask distributed cluster.

A *job* ``job(source, target) -> figures`` reads one file, transforms it and writes the result
(atomically: a temporary file renamed into place, as every format writes). Each file's outcome is a
:class:`FileResult`; a file that fails is reported with its error and the batch goes on. An output
that exists is whole, so with ``resume`` its file counts as done and is not run again. On a cluster a
worker lost mid-run has its files run again on another (Dask reschedules a lost worker's tasks); the
output folder must then be one every worker writes to (a shared file system).
"""

import itertools
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from trackcore.errors import ParameterError, TrackError

EXTENSIONS = (".bvh", ".trk")


@dataclass
class FileResult:
    """What became of one file: ``status`` is "ok", "error", or "done" (written by an earlier run)."""

    input: str
    output: str
    status: str
    error: str | None = None
    figures: dict = field(default_factory=dict)
    seconds: float = 0.0

    def as_dict(self):
        return {"input": self.input, "output": self.output, "status": self.status, "error": self.error,
                "elapsed_s": round(self.seconds, 4), **self.figures}


def motion_files(directory):
    """Every motion file below ``directory``, sorted."""
    directory = Path(directory)
    if not directory.is_dir():
        raise ParameterError(f"{directory} is not a directory")
    return sorted(p for p in directory.rglob("*") if p.is_file() and p.suffix.lower() in EXTENSIONS)


def run_file(job, source, target):
    """Run ``job`` on one file; a FileResult (a failure is its ``error``, never raised)."""
    started = time.perf_counter()
    try:
        Path(target).parent.mkdir(parents=True, exist_ok=True)
        figures = job(source, target)
        return FileResult(str(source), str(target), "ok", None, figures, time.perf_counter() - started)
    except Exception as error:  # one bad file is reported, never fatal to the batch
        message = str(error) if isinstance(error, TrackError) else f"{type(error).__name__}: {error}"
        return FileResult(str(source), str(target), "error", message, {}, time.perf_counter() - started)


def run_library(job, source, target, suffix=None, jobs=None, scheduler=None, resume=False, progress=None):
    """Run ``job`` on every motion file below ``source``, writing under ``target`` at the same relative
    path (with the extension ``suffix``, default each file's own); a list of FileResult in file order.

    ``jobs`` local worker processes (default: every core), or ``scheduler`` the address of a Dask
    scheduler (``tcp://host:port``) to send the files to (the largest first, in either case); ``resume``
    counts a file whose output exists as done; ``progress(done, total, result)`` is called as each file
    finishes.
    """
    source, target = Path(source), Path(target)
    files = motion_files(source)
    if target.resolve() == source.resolve():
        raise ParameterError("the output directory must differ from the input directory")
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ParameterError(f"{target}: cannot make the output folder: {error.strerror or error}") from None
    tasks = [(str(f), str((target / f.relative_to(source)).with_suffix(suffix or f.suffix))) for f in files]
    results = {src: FileResult(src, dst, "done") for src, dst in tasks if resume and Path(dst).is_file()}
    # the largest files first: a long take started last would leave the other workers idle at the end
    todo = sorted(((src, dst) for src, dst in tasks if src not in results), key=lambda t: -os.path.getsize(t[0]))
    runner = _on_cluster(job, todo, scheduler) if scheduler else _on_local_cores(job, todo, jobs)
    for finished, result in enumerate(itertools.chain(list(results.values()), runner), 1):
        results[result.input] = result
        if progress:
            progress(finished, len(tasks), result)
    return [results[src] for src, _ in tasks]


def _on_local_cores(job, tasks, jobs):
    """The FileResults of ``tasks`` run on ``jobs`` local processes (in this one when 1), as they finish."""
    from concurrent.futures import ProcessPoolExecutor, as_completed

    jobs = max(1, min(jobs or os.cpu_count() or 1, len(tasks) or 1))
    if jobs == 1:
        for src, dst in tasks:
            yield run_file(job, src, dst)
        return
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for future in as_completed([pool.submit(run_file, job, src, dst) for src, dst in tasks]):
            yield future.result()


def _on_cluster(job, tasks, address):
    """The FileResults of ``tasks`` run on the Dask cluster at ``address``, as they finish."""
    try:
        from distributed import Client, as_completed as finished
    except ImportError:
        raise ParameterError("--scheduler needs Dask distributed: pip install 'trackcore[cluster]'") from None
    try:
        client = Client(address, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as error:
        raise ParameterError(f"--scheduler {address}: cannot reach a Dask scheduler there ({error})") from None
    with client:
        futures = client.map(run_file, [job] * len(tasks), [s for s, _ in tasks], [d for _, d in tasks],
                             pure=False)
        task_of = {future.key: task for future, task in zip(futures, tasks)}
        for future in finished(futures, loop=client.loop):
            try:
                yield future.result()
            except Exception as error:  # the task itself never raises: its workers were lost too often
                src, dst = task_of[future.key]
                yield FileResult(src, dst, "error", f"the cluster could not run it: {type(error).__name__}: {error}")


class ProgressBar:
    """A one-line progress bar on a terminal; silent when the stream is not one."""

    def __init__(self, stream=None, width=30):
        self.stream = stream or sys.stderr
        self.width = width
        self.active = hasattr(self.stream, "isatty") and self.stream.isatty()

    def __call__(self, done, total, result):
        if not self.active:
            return
        filled = int(self.width * done / max(total, 1))
        name = Path(result.input).name[:30]
        self.stream.write(f"\r[{'#' * filled}{'.' * (self.width - filled)}] {done}/{total} {name:<30}")
        if done == total:
            self.stream.write("\n")
        self.stream.flush()


@dataclass(frozen=True)
class Column:
    """A column of the summary table: its title and width, a file's cell from its figures, and the total
    row's cell from every ok file's figures (blank when None)."""

    title: str
    width: int
    cell: object
    total: object = None


def summary_table(results, columns):
    """A text table: one line per file, then the totals."""
    header = f"{'file':<40} " + " ".join(f"{c.title:>{c.width}}" for c in columns) + "  status"
    lines = [header, "-" * len(header)]
    blank = " ".join(" " * c.width for c in columns)
    for r in results:
        name = Path(r.input).name[:40]
        if r.status == "ok":
            lines.append(f"{name:<40} " + " ".join(f"{c.cell(r.figures):>{c.width}}" for c in columns) + "  ok")
        elif r.status == "done":
            lines.append(f"{name:<40} {blank}  done before")
        else:
            lines.append(f"{name:<40} {blank}  error: {r.error}")
    ok = [r.figures for r in results if r.status == "ok"]
    failed = sum(r.status == "error" for r in results)
    done = sum(r.status == "done" for r in results)
    count = f"{len(results)} files, {failed} failed" + (f", {done} done before" if done else "")
    totals = " ".join(f"{(c.total(ok) if c.total else ''):>{c.width}}" for c in columns)
    lines.append("-" * len(header))
    lines.append(f"{count:<40} {totals}".rstrip())
    return "\n".join(lines)
