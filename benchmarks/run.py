"""Run every benchmark (``python benchmarks/run.py [name ...]``); exit 1 if any figure misses its bar."""

import runpy
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(names):
    sys.path.insert(0, str(HERE))
    scripts = sorted(HERE.glob("bench_*.py"))
    if names:
        scripts = [s for s in scripts if any(n in s.stem for n in names)]
    failed = []
    for script in scripts:
        print(f"== {script.stem}", flush=True)
        sys.argv = [str(script)]  # each benchmark with its own defaults, not this command's names
        try:
            runpy.run_path(str(script), run_name="__main__")
        except SystemExit as done:
            if done.code:
                failed.append(script.stem)
    print(f"== {len(scripts) - len(failed)} of {len(scripts)} benchmarks met their bars"
          + (f"; missed: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
