"""The studio on the shared 120 Hz CMU clip (96 tracks x 2,752 keys), in headless Chromium (software WebGL).

Three figures, each against the issue's bar:
- open: from the page's navigation to its first drawn figure and curves (the server has read the
  file; its start-up, reading the BVH, is printed beside) at most 2 s;
- a key drag: from each pointer event to the drawing of the curve and figure it caused, p95 at
  most 50 ms, with the server's edit time at most 5 ms median;
- playback with the curve editor open: at least 30 frames drawn per second, printed beside the
  page's idle frame rate (paints per second with nothing to draw) measured in the same run, and
  the browser's CPU time per frame drawn (its processes' user and system time, read from /proc:
  what a frame costs, whatever else the machine is doing).
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from _timing import report

ROOT = Path(__file__).resolve().parents[1]
CLIP = ROOT.parent / "shared" / "data" / "bvh" / "cmu_01_01.bvh"
# WebGL in software (SwiftShader); the page is composited in software too, which on a machine without a GPU
# is several times faster than compositing through SwiftShader (see docs/studio.md, "Speed")
ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--disable-gpu-compositing", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]
VIEWPORT = {"width": 1400, "height": 860}
OPENS = 5
DRAG_STEPS = 120
PLAY_SECONDS = 4.0
KNEE = "LeftLeg.Xrotation"
PAINTS = """(seconds) => new Promise((done) => {
  let paints = 0; const start = performance.now();
  const step = () => { paints++; if (performance.now() - start < 1000 * seconds) requestAnimationFrame(step);
    else done(paints / ((performance.now() - start) / 1000)); };
  requestAnimationFrame(step);
})"""


def browser_cpu():
    """CPU seconds used so far by the browser's processes (this process's descendants), by kind."""
    parents, kinds = {}, {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            command = (entry / "cmdline").read_bytes().decode(errors="replace")
        except OSError:
            continue
        fields = stat[stat.rfind(")") + 2:].split()
        parents.setdefault(int(fields[1]), []).append(int(entry.name))
        kind = "GPU process" if "--type=gpu-process" in command else "renderer" if "--type=renderer" in command \
            else "browser" if "chrom" in command else None
        if kind:
            kinds[int(entry.name)] = (kind, (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK"))
    used, todo = {}, [os.getpid()]
    while todo:
        for child in parents.get(todo.pop(), []):
            todo.append(child)
            if child in kinds:
                kind, seconds = kinds[child]
                used[kind] = used.get(kind, 0.0) + seconds
    return used


def start_studio():
    started = time.perf_counter()
    process = subprocess.Popen([sys.executable, "-m", "trackcore.cli", "studio", str(CLIP), "--port", "0",
                                "--no-browser", "--json"], cwd=ROOT, stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    url = json.loads(process.stdout.readline())["url"]
    return process, url, time.perf_counter() - started


def open_page(browser, url):
    """A new page on the studio; the milliseconds from its navigation to the first drawn figure and curves."""
    page = browser.new_page(viewport=VIEWPORT)
    page.goto(url)
    page.wait_for_function("window.trackStudio && window.trackStudio.stats.firstDrawMs !== null", timeout=60000)
    return page, page.evaluate("window.trackStudio.stats.firstDrawMs")


def drag_a_key(page):
    """Select the knee, zoom in until its keys are 12 px apart, drag one up and down; the page's figures."""
    box = page.get_by_test_id("track-search")
    box.fill(KNEE)
    box.press("Enter")
    page.wait_for_function(f"window.trackStudio.state().selected[0] === {KNEE!r}")
    index = 1400
    curves = page.get_by_test_id("curves").bounding_box()
    for _ in range(60):
        a, b = (page.evaluate(f"window.trackStudio.keyAt({KNEE!r}, {i})") for i in (index, index + 1))
        if a["x"] is not None and b["x"] is not None and b["x"] - a["x"] > 12:
            break
        target = a if a["x"] is not None else {"x": curves["x"] + curves["width"] / 2}
        page.mouse.move(target["x"], curves["y"] + curves["height"] / 2)
        page.mouse.wheel(0, -100)
        page.evaluate("new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)))")
    key = page.evaluate(f"window.trackStudio.keyAt({KNEE!r}, {index})")
    page.mouse.click(key["x"], curves["y"] + 8)  # the play head on the key: every step moves the figure too
    page.wait_for_function(f"Math.abs(window.trackStudio.state().time - {key['t']}) < 1e-9")
    page.evaluate("window.trackStudio.stats.dragLatencyMs.length = 0; window.trackStudio.stats.serverEditMs.length = 0;"
                  "window.trackStudio.stats.dragPhasesMs.length = 0;"
                  "for (const k in window.trackStudio.stats.workMs) window.trackStudio.stats.workMs[k] = 0")
    page.mouse.move(key["x"], key["y"])
    page.mouse.down()
    for step in range(DRAG_STEPS):
        page.mouse.move(key["x"], key["y"] - 40 * np.sin(np.pi * (step + 1) / DRAG_STEPS * 2))
    page.mouse.up()
    page.wait_for_function("window.trackStudio.state().idle")
    page.evaluate("new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)))")
    stats = page.evaluate("window.trackStudio.stats")
    print("page work during the drag (ms):", {k: round(v) for k, v in stats["workMs"].items()})
    phases = np.array(stats["dragPhasesMs"])
    for label, q in (("median", 50), ("p95", 95)):
        row = np.percentile(phases, q, axis=0)
        print(f"per request, {label}: event to sent {row[0]:.1f} ms, round trip {row[1]:.1f} ms, reply to drawn "
              f"{row[2]:.1f} ms ({len(phases)} requests)")
    return np.array(stats["dragLatencyMs"]), np.array(stats["serverEditMs"])


def playback(page):
    """Frames drawn per second while playing with the curve editor open, the play heads placed per second,
    the idle paint rate, and the browser's CPU milliseconds per frame drawn (by process kind)."""
    page.keyboard.press("Escape")
    idle = page.evaluate(PAINTS, PLAY_SECONDS / 2)
    page.get_by_test_id("curves").press("Home")
    before = page.evaluate("[window.trackStudio.stats.framesDrawn, window.trackStudio.stats.headsPlaced]")
    page.evaluate("for (const k in window.trackStudio.stats.workMs) window.trackStudio.stats.workMs[k] = 0")
    cpu_before = browser_cpu()
    started = time.perf_counter()
    page.get_by_test_id("play").click()
    time.sleep(PLAY_SECONDS)
    after = page.evaluate("[window.trackStudio.stats.framesDrawn, window.trackStudio.stats.headsPlaced]")
    elapsed = time.perf_counter() - started
    cpu = {kind: seconds - cpu_before.get(kind, 0.0) for kind, seconds in browser_cpu().items()}
    work = page.evaluate("window.trackStudio.stats.workMs")
    print("page work per second of playback (ms):", {k: round(v / elapsed) for k, v in work.items()})
    page.get_by_test_id("play").click()
    frames = after[0] - before[0]
    per_frame = {kind: 1000 * seconds / max(frames, 1) for kind, seconds in cpu.items()}
    return frames / elapsed, (after[1] - before[1]) / elapsed, idle, per_frame


def main():
    from playwright.sync_api import sync_playwright

    process, url, startup = start_studio()
    try:
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
            opens = []
            for _ in range(OPENS):
                page, ms = open_page(browser, url)
                opens.append(ms / 1000)
                page.close()
            page, _ = open_page(browser, url)
            latency, server = drag_a_key(page)
            drawn, heads, idle, per_frame = playback(page)
            browser.close()
    finally:
        process.terminate()
        process.wait(10)
    opened = float(np.median(opens))
    print(f"open: server start-up (reads the BVH) {startup:.2f} s; page to first figure and curves: median "
          f"{opened:.2f} s of {OPENS} ({', '.join(f'{s:.2f}' for s in opens)})")
    print(f"key drag: {latency.size} pointer events, latency median {np.median(latency):.1f} ms, p95 "
          f"{np.percentile(latency, 95):.1f} ms; server edit median {np.median(server):.2f} ms over {server.size} edits")
    print(f"playback: {drawn:.1f} frames drawn/s (play heads placed {heads:.1f}/s), idle page {idle:.1f} paints/s; "
          f"browser CPU per frame drawn {sum(per_frame.values()):.1f} ms ("
          + ", ".join(f"{kind} {ms:.1f}" for kind, ms in sorted(per_frame.items())) + ")")
    ok = report("open to first drawn figure and curves / 2 s", opened / 2.0, 1.0, higher_is_better=False)
    ok &= report("key drag p95 latency / 50 ms", np.percentile(latency, 95) / 50.0, 1.0, higher_is_better=False)
    ok &= report("server edit median / 5 ms", np.median(server) / 5.0, 1.0, higher_is_better=False)
    ok &= report("playback frames drawn / 30 per second", drawn / 30.0, 1.0)
    print(f"playback frames drawn / idle page paints: {drawn / idle:.2f}x (the display's share the studio keeps)")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
