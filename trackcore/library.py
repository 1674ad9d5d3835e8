"""Compress a whole motion library (every .bvh and .trk below a directory) on all cores.

Each file is read, compressed and written under the output directory at the same
relative path; a file that fails is reported with its error and skipped.
"""

import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from trackcore.errors import ParameterError, TrackError

EXTENSIONS = (".bvh", ".trk")


@dataclass
class FileResult:
    """What became of one file: ``status`` is "ok" or "error"."""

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


def compress_file(source, target, bound, method="refit", metric="position"):
    """Read, compress and write one file; returns a FileResult (a failure is its ``error``, never raised).

    ``bound(hierarchy, names)`` gives the file's tolerance in :func:`~trackcore.compress.compress`'s
    units (a module-level function or a partial of one, so that worker processes can receive it).
    """
    from trackcore import formats
    from trackcore.compress import compress_motion

    started = time.perf_counter()
    try:
        motion = formats.read(source)
        tolerance = bound(motion.hierarchy, motion.sequence.names)
        compressed, report = compress_motion(motion, tolerance, method, metric)
        Path(target).parent.mkdir(parents=True, exist_ok=True)
        formats.write(target, compressed)
        return FileResult(str(source), str(target), "ok", None, report.figures(motion.hierarchy),
                          time.perf_counter() - started)
    except Exception as error:  # one bad file is reported, never fatal to the batch
        return FileResult(str(source), str(target), "error", f"{type(error).__name__}: {error}"
                          if not isinstance(error, TrackError) else str(error), {}, time.perf_counter() - started)


def compress_library(source, target, bound, method="refit", metric="position", jobs=None, progress=None):
    """Compress every motion file below ``source`` into ``target`` as .trk files (a format that holds
    keys), keeping the folders; a list of FileResult.

    ``bound`` as in :func:`compress_file`; ``jobs`` worker processes (default: every core);
    ``progress(done, total, result)`` is called as each file finishes.
    """
    files = motion_files(source)
    source, target = Path(source), Path(target)
    if target.resolve() == source.resolve():
        raise ParameterError("the output directory must differ from the input directory")
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ParameterError(f"{target}: cannot make the output folder: {error.strerror or error}") from None
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(files) or 1))
    tasks = [(f, (target / f.relative_to(source)).with_suffix(".trk")) for f in files]  # .trk holds keys
    results = []
    if jobs == 1:
        for k, (src, dst) in enumerate(tasks, 1):
            results.append(compress_file(src, dst, bound, method, metric))
            if progress:
                progress(k, len(tasks), results[-1])
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = [pool.submit(compress_file, src, dst, bound, method, metric) for src, dst in tasks]
            for k, future in enumerate(as_completed(futures), 1):
                results.append(future.result())
                if progress:
                    progress(k, len(tasks), results[-1])
    order = {str(src): k for k, (src, _) in enumerate(tasks)}
    return sorted(results, key=lambda r: order[r.input])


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


def summary_table(results):
    """A text table: one line per file, then the totals."""
    header = f"{'file':<40} {'keys before':>12} {'keys after':>11} {'kept':>7} {'max pos err':>12}  status"
    lines = [header, "-" * len(header)]
    before = after = 0
    for r in results:
        name = Path(r.input).name[:40]
        if r.status == "ok":
            f = r.figures
            before, after = before + f["keys_before"], after + f["keys_after"]
            error = "-" if f.get("max_position_error") is None else f"{f['max_position_error']:.4g}"
            lines.append(f"{name:<40} {f['keys_before']:>12} {f['keys_after']:>11} {f['kept_ratio']:>7.3f} "
                         f"{error:>12}  ok")
        else:
            lines.append(f"{name:<40} {'':>12} {'':>11} {'':>7} {'':>12}  error: {r.error}")
    failed = sum(r.status != "ok" for r in results)
    ratio = after / before if before else 1.0
    lines.append("-" * len(header))
    lines.append(f"{f'{len(results)} files, {failed} failed':<40} {before:>12} {after:>11} {ratio:>7.3f}")
    return "\n".join(lines)
