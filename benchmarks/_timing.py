"""Timing helpers for the benchmarks: best of several interleaved runs, printed as ratios."""

import time


def best_time(function, repeat=5):
    """The shortest of ``repeat`` wall-clock runs of ``function()`` (seconds)."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def interleaved(functions, repeat=5):
    """Best times of several functions, run in turn so machine noise hits them alike."""
    best = {name: float("inf") for name in functions}
    for _ in range(repeat):
        for name, function in functions.items():
            start = time.perf_counter()
            function()
            best[name] = min(best[name], time.perf_counter() - start)
    return best


def interleaved_each(functions, items, repeat=7):
    """Summed over ``items``, the best time of each function on each item, the functions run on one item
    after the other: noise on a busy machine hits them alike and a preempted run is dropped item by item."""
    best = {name: [float("inf")] * len(items) for name in functions}
    for _ in range(repeat):
        for k, item in enumerate(items):
            for name, function in functions.items():
                start = time.perf_counter()
                function(*item)
                best[name][k] = min(best[name][k], time.perf_counter() - start)
    return {name: sum(times) for name, times in best.items()}


def report(label, ratio, bar, higher_is_better=True):
    """One line: the figure, the bar it must meet, and whether it does."""
    ok = ratio >= bar if higher_is_better else ratio <= bar
    sign = ">=" if higher_is_better else "<="
    print(f"{label}: {ratio:.2f}x (bar {sign} {bar}x) {'PASS' if ok else 'FAIL'}")
    return ok
