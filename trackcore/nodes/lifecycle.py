"""What every daemon shares: stopping cleanly on SIGINT/SIGTERM, and talking only to terminals."""

import json
import signal
import sys

from trackcore.formats import json_safe


def stop_on_signals(stop):
    """Call ``stop()`` on SIGINT or SIGTERM instead of raising, so the daemon can finish its work."""
    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, lambda *_: stop())


def status(text, end="\n"):
    """A progress or status line on stderr, only when stderr is a terminal (``end="\\r"``: redraw)."""
    if sys.stderr.isatty():
        print(text, file=sys.stderr, end=end, flush=True)


def event(enabled, **fields):
    """One JSON line on stdout (``--json``), flushed at once so a reading process sees it now."""
    if enabled:
        print(json.dumps(json_safe(fields), allow_nan=False), flush=True)
