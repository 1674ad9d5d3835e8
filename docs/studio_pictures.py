"""Make the pictures of docs/studio.md from the real page: `python docs/studio_pictures.py`.

Starts `track studio` on the shared CMU clip (and, for the last pictures, a broker, `track run
walking`, `track run ik` and `track studio --bus`), drives the page in headless Chromium with the mouse and the
keyboard, and writes docs/studio*.png.
"""

import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLIP = ROOT.parent / "shared" / "data" / "bvh" / "cmu_01_01.bvh"
ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--disable-gpu-compositing", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]
KNEE = "LeftLeg.Xrotation"


def track(*args, env=None, cwd=ROOT):
    return subprocess.Popen([sys.executable, "-m", "trackcore.cli", *map(str, args)], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, env={**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})})


def ready(process):
    return json.loads(process.stdout.readline())


def settle(page):
    page.wait_for_function("window.trackStudio.state().idle")
    page.evaluate("new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)))")
    time.sleep(0.3)


def select(page, text):
    box = page.get_by_test_id("track-search")
    box.fill(text)
    box.press("Enter")
    settle(page)


def zoom_on(page, index, spacing=18):
    """Wheel-zoom the curve editor about key ``index`` of the knee until keys are ``spacing`` px apart."""
    curves = page.get_by_test_id("curves").bounding_box()
    for _ in range(80):
        a, b = (page.evaluate(f"window.trackStudio.keyAt({KNEE!r}, {i})") for i in (index, index + 1))
        if a["x"] is not None and b["x"] is not None and b["x"] - a["x"] > spacing:
            return a
        page.mouse.move(a["x"] if a["x"] is not None else curves["x"] + curves["width"] / 2,
                        curves["y"] + curves["height"] / 2)
        page.mouse.wheel(0, -100)
        settle(page)
    raise RuntimeError("could not zoom in")


def editing(browser, url):
    page = browser.new_page(viewport={"width": 1500, "height": 900})
    page.goto(url)
    page.wait_for_function("window.trackStudio && window.trackStudio.stats.firstDrawMs !== null", timeout=60000)
    select(page, "leftleg")
    page.locator("#show-slopes").check()
    key = zoom_on(page, 1180, spacing=22)
    page.mouse.click(key["x"], key["y"])
    curves = page.get_by_test_id("curves").bounding_box()
    page.mouse.click(key["x"], curves["y"] + 8)
    settle(page)
    page.mouse.move(key["x"], key["y"])
    page.mouse.down()
    page.mouse.move(key["x"], key["y"] - 45, steps=6)
    page.mouse.up()
    settle(page)
    page.screenshot(path=ROOT / "docs" / "studio.png")
    page.close()


def compressing(browser, url):
    page = browser.new_page(viewport={"width": 1500, "height": 900})
    page.goto(url)
    page.wait_for_function("window.trackStudio && window.trackStudio.stats.firstDrawMs !== null", timeout=60000)
    while page.evaluate("window.trackStudio.state().undo.length"):  # the first picture's edit
        page.get_by_test_id("undo").click()
        settle(page)
    page.get_by_test_id("compress-tolerance").fill("1%")
    page.get_by_test_id("compress").click()
    page.wait_for_function("!document.getElementById('apply').disabled", timeout=60000)
    page.get_by_test_id("apply").click()
    page.wait_for_function("window.trackStudio.state().undo.length === 1", timeout=60000)
    select(page, "leftleg.x")
    zoom_on(page, 40, spacing=70)
    page.locator("#add-floor").click()
    page.locator('.constraint[data-kind="floor"] input[data-field="height"]').fill("1.5")
    page.locator("#effectors").fill("LeftFoot, LeftToeBase.end, RightFoot, RightToeBase.end")
    settle(page)
    page.screenshot(path=ROOT / "docs" / "studio-compress.png")
    page.close()


def on_the_bus(browser):
    with socket.socket() as a, socket.socket() as b:
        a.bind(("127.0.0.1", 0))
        b.bind(("127.0.0.1", 0))
        env = {"TRACK_BUS_PUB": f"tcp://127.0.0.1:{a.getsockname()[1]}",
               "TRACK_BUS_SUB": f"tcp://127.0.0.1:{b.getsockname()[1]}"}
    started = [track("bus", "--json", env=env)]
    try:
        ready(started[0])
        started.append(track("run", "walking", "--json", env=env))
        ready(started[-1])
        started.append(track("run", "ik", "--param", "root=r_shoulder", "--param", "end=r_hand", "--json", env=env))
        ready(started[-1])
        with tempfile.TemporaryDirectory() as folder:
            started.append(track("studio", "--bus", "--port", 0, "--no-browser", "--json", env=env, cwd=folder))
            url = ready(started[-1])["url"]
            page = browser.new_page(viewport={"width": 1500, "height": 900})
            page.goto(url)
            page.wait_for_function("window.trackStudio.live('walking') !== null", timeout=60000)
            page.select_option("#live-figure", "walking")
            page.get_by_test_id("record").click()
            time.sleep(3)
            page.get_by_test_id("record").click()
            page.wait_for_function("window.trackStudio.state().undo.length === 1", timeout=60000)
            select(page, "l_knee.flexion")
            page.locator("#live-box").scroll_into_view_if_needed()
            settle(page)
            page.screenshot(path=ROOT / "docs" / "studio-bus.png")
            posture_design(page)
            page.close()
    finally:
        for process in started:
            process.terminate()
            process.wait(10)


def posture_design(page):
    """The IK figure's right hand sent to a target placed on the edited figure's head: the target drawn white
    with its axes, the IK figure (green) reaching for it."""
    page.wait_for_function("window.trackStudio.live('ik') !== null", timeout=60000)
    page.keyboard.press("Control+z")  # back to the figure at rest, beside the IK figure
    page.wait_for_function("window.trackStudio.state().undo.length === 0", timeout=60000)
    page.locator("#ik-place").click()
    head = page.evaluate("window.trackStudio.jointAt('head')")
    page.mouse.click(head["x"], head["y"])
    time.sleep(3)  # the chain takes a bounded step per frame
    page.locator("#ik-controls").scroll_into_view_if_needed()
    settle(page)
    page.screenshot(path=ROOT / "docs" / "studio-ik.png")


def main():
    from playwright.sync_api import sync_playwright

    process = track("studio", CLIP, "--port", 0, "--no-browser", "--json")
    try:
        url = ready(process)["url"]
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
            editing(browser, url)
            compressing(browser, url)
            on_the_bus(browser)
            browser.close()
    finally:
        process.terminate()
        process.wait(10)
    print("wrote docs/studio.png, docs/studio-compress.png, docs/studio-bus.png, docs/studio-ik.png")


if __name__ == "__main__":
    main()
