"""The folder form of the batch verbs (compress, convert, correct): every .bvh and .trk below INPUT,
written under OUTPUT, on local processes or a Dask distributed cluster, with a progress bar and a
summary table (or JSON)."""

import sys

from trackcore.commands._common import print_json
from trackcore.errors import ParameterError


def add_batch_options(parser):
    """--jobs, --scheduler and --resume, which apply when INPUT is a folder."""
    parser.add_argument("--jobs", type=int, default=None,
                        help="a folder: worker processes on this machine (default: all cores)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="a folder: send the files to this Dask distributed scheduler instead "
                             "(pip install 'trackcore[cluster]'; OUTPUT must be a folder every worker writes to)")
    parser.add_argument("--resume", action="store_true",
                        help="a folder: skip every file whose output exists (outputs are written whole or not at all)")


def refuse_batch_options(args):
    """One line for a folder's options given with one file."""
    given = [name for name, on in (("--jobs", args.jobs is not None), ("--scheduler", args.scheduler),
                                   ("--resume", args.resume)) if on]
    if given:
        raise ParameterError(f"{', '.join(given)} {'applies' if len(given) == 1 else 'apply'} to a folder of "
                             "motion files, not to one file")


def run_folder(args, job, suffix, columns, present=dict):
    """Run ``job`` on every motion file below ``args.input`` and report: the exit status (1 when a file failed).

    ``suffix`` is the outputs' extension (None: each input's own), ``columns`` the summary table's
    (:class:`trackcore.library.Column`), ``present`` turns one file's JSON record into what the verb prints.
    """
    from trackcore.library import ProgressBar, run_library, summary_table

    if args.jobs is not None and args.jobs < 1:
        raise ParameterError("--jobs must be at least 1")
    if args.jobs is not None and args.scheduler:
        raise ParameterError("--jobs counts local processes: a --scheduler's cluster has workers of its own")
    if args.scheduler and "://" not in args.scheduler:
        raise ParameterError(f"--scheduler {args.scheduler!r}: expected an address like tcp://HOST:PORT")
    results = run_library(job, args.input, args.output, suffix, args.jobs, args.scheduler, args.resume,
                          None if args.json else ProgressBar(sys.stderr))
    failed = [r for r in results if r.status == "error"]
    for r in failed:
        print(f"track: skipped {r.input}: {r.error}", file=sys.stderr)
    if args.json:
        print_json({"input": args.input, "output": args.output, "files": [present(r.as_dict()) for r in results],
                    "count": len(results), "failed": len(failed),
                    "done_before": sum(r.status == "done" for r in results)})
    else:
        print(summary_table(results, columns))
    return 1 if failed else 0
