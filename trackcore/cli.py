"""The `track` command: parse, call one function, print.

Each verb is a module in `trackcore.commands` defining `VERB`, `HELP`, `EXAMPLE`,
`add_arguments(parser)` and `run(args) -> int`; modules are discovered, so a verb is
added by adding its module. User errors print `track: error: ...` and exit 2.
"""

import argparse
import importlib
import pkgutil
import re
import sys

from trackcore import commands
from trackcore.errors import TrackError


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        print(f"track: error: {message}", file=sys.stderr)
        raise SystemExit(2)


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
    args = parser.parse_args(argv)
    if not getattr(args, "run", None):
        parser.print_help()
        return 2
    try:
        return args.run(args) or 0
    except TrackError as error:
        print(f"track: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
