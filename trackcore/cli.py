"""The `track` command: parse, call one function, print.

Each verb is a module in `trackcore.commands` defining `VERB`, `HELP`, `EXAMPLE`,
`add_arguments(parser)` and `run(args) -> int`; modules are discovered, so a verb is
added by adding its module. User errors print `track: error: ...` and exit 2; so do the
failures of the system a user causes (a path that cannot be written, a full disk, too
little memory), which are no program error.
"""

import argparse
import importlib
import pkgutil
import re
import sys

from trackcore import __version__, commands
from trackcore.errors import TrackError


class _UsageError(Exception):
    """Arguments argparse refused; :func:`main` prints it as the one error line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise _UsageError(f"{message} (see {self.prog} --help)")


def _verb_modules():
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda i: i.name):
        if not info.name.startswith("_"):
            yield importlib.import_module(f"{commands.__name__}.{info.name}")


def build_parser():
    parser = _Parser(
        prog="track",
        description="Design and correct the motion of articulated figures.",
        epilog="example: track demo --out ./track-demo",
    )
    parser.add_argument("--version", action="version", version=f"track (trackcore) {__version__}")
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", parser_class=_Parser)
    for module in _verb_modules():
        sub = verbs.add_parser(
            module.VERB,
            help=re.split(r"[:;]", module.HELP)[0],
            description=module.HELP,
            epilog=f"example: {module.EXAMPLE}",
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        module.add_arguments(sub)
        sub.set_defaults(run=module.run)
    return parser


def main(argv=None):
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as error:
        return _error(error)
    if not getattr(args, "run", None):
        parser.print_help()
        return 2
    try:
        return args.run(args) or 0
    except TrackError as error:
        return _error(error)
    except BrokenPipeError:
        return 0
    except OSError as error:
        where = f"{error.filename}: " if error.filename else ""
        return _error(f"{where}{error.strerror or error}")
    except MemoryError:
        return _error("not enough memory for this (try a lower --rate or a shorter span)")
    except KeyboardInterrupt:
        return 130


def _error(message):
    print(f"track: error: {message}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
