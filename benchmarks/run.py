"""Run every benchmark (``python benchmarks/run.py [name ...]``); exit 1 if any misses its bar or fails.

Each benchmark runs as a process of its own with its own defaults, so one that fails (a missing
reference library, a crash) is reported and the ones after it still run.
"""

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(names):
    scripts = sorted(HERE.glob("bench_*.py"))
    if names:
        scripts = [s for s in scripts if any(n in s.stem for n in names)]
    failed = []
    for script in scripts:
        print(f"== {script.stem}", flush=True)
        code = subprocess.run([sys.executable, str(script)], cwd=HERE).returncode
        if code:
            failed.append(script.stem)
            print(f"== {script.stem}: {'missed its bar' if code == 1 else f'failed (exit status {code})'}",
                  flush=True)
    print(f"== {len(scripts) - len(failed)} of {len(scripts)} benchmarks met their bars"
          + (f"; missed or failed: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
