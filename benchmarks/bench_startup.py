"""Start-up: `track --help` and `track info` of a small file, each a fresh process, best of interleaved
rounds, against the interpreter's own start-up and `import numpy` measured in the same run.

Bar: each within 0.25 s. The machine's load moves every figure alike; the ratio against
`python -c "import numpy"` (which `track info` cannot do without) says how much trackcore adds.
"""

import subprocess
import sys
import time
from pathlib import Path

from _timing import report

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh"
SMALL = DATA / "simple_2joint.bvh"
BAR_S = 0.25
ROUNDS = 15

COMMANDS = {
    "track --help": [sys.executable, "-m", "trackcore.cli", "--help"],
    "track info": [sys.executable, "-m", "trackcore.cli", "info", str(SMALL)],
    "python": [sys.executable, "-c", "pass"],
    "import numpy": [sys.executable, "-c", "import numpy"],
}


def run(argv):
    started = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - started


def main():
    best = {name: float("inf") for name in COMMANDS}
    for _ in range(ROUNDS):
        for name, argv in COMMANDS.items():
            best[name] = min(best[name], run(argv))
    print("start-up, best of {}: ".format(ROUNDS)
          + ", ".join(f"{name} {seconds * 1e3:.0f} ms" for name, seconds in best.items()))
    results = []
    for name in ("track --help", "track info"):
        print(f"  {name}: {best[name] / best['import numpy']:.2f}x the time of python -c 'import numpy'")
        results.append(report(f"start-up {name} (small file) vs the 0.25 s bar", best[name] / BAR_S, 1.0,
                              higher_is_better=False))
    return all(results)


if __name__ == "__main__":
    raise SystemExit(0 if main() else 1)
