"""The viewer at 120 Hz input: frames received and drawn per second in headless Chromium, and latency.

A real session on loopback (broker, `track play --loop` of the shared 120 Hz CMU clip,
`track view`) watched by the page for a few seconds. Bars: the page receives at least 90%
of the frames published, and draws a new frame at (nearly) every paint it makes, so the
draw rate is bounded by the display, never by a backlog.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

from _timing import report

ROOT = Path(__file__).resolve().parents[1]
CLIP = ROOT.parent / "shared" / "data" / "bvh" / "cmu_01_01.bvh"
SECONDS = 5.0
ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]
PAINTS = """() => new Promise((done) => {
  let paints = 0; const start = performance.now();
  const step = () => { paints++; if (performance.now() - start < 1000) requestAnimationFrame(step); else done(paints); };
  requestAnimationFrame(step);
})"""


def free_port():
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def main():
    from playwright.sync_api import sync_playwright

    env = {**os.environ, "TRACK_BUS_PUB": f"tcp://127.0.0.1:{free_port()}",
           "TRACK_BUS_SUB": f"tcp://127.0.0.1:{free_port()}"}
    started = []

    def track(*args):
        process = subprocess.Popen([sys.executable, "-m", "trackcore.cli", *map(str, args)], env=env, cwd=ROOT,
                                   stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        started.append(process)
        return process

    try:
        track("bus", "--json").stdout.readline()
        url = json.loads(track("view", "--port", 0, "--json").stdout.readline())["url"]
        track("play", CLIP, "--loop", "--figure", "bench")
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 760})
            page.goto(url)
            page.wait_for_function("(window.trackViewer.stats.lastFrame.bench || {n: 0}).n > 120", timeout=20000)
            before, begun = page.evaluate("window.trackViewer.stats"), time.monotonic()
            paints = [page.evaluate(PAINTS) for _ in range(int(SECONDS))]
            after, elapsed = page.evaluate("window.trackViewer.stats"), time.monotonic() - begun
            browser.close()
    finally:
        for process in started:
            process.terminate()
        for process in started:
            process.wait(10)
    published = (after["lastFrame"]["bench"]["n"] - before["lastFrame"]["bench"]["n"]) / elapsed
    received = (after["framesReceived"] - before["framesReceived"]) / elapsed
    drawn = (after["framesDrawn"] - before["framesDrawn"]) / elapsed
    paint_rate = sum(paints) / len(paints)
    print(f"published {published:.0f}/s, received {received:.0f}/s, drawn {drawn:.0f}/s, "
          f"page paints {paint_rate:.0f}/s, latency {after['latencyMs']:.1f} ms, "
          f"dropped {after['dropped'] - before['dropped']} in {elapsed:.1f} s")
    ok = report("frames received / published", received / published, 0.9)
    ok &= report("frames drawn / page paints", drawn / paint_rate, 0.8)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
