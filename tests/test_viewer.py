"""The viewer end to end: broker, `track play` of a shared BVH file, `track view`, and the page in headless Chromium.

Everything runs on loopback, started by this module and stopped at its end. The page is
driven with Playwright for Python using Debian's Chromium (never a downloaded browser).
"""

import io
import math
import os
import shutil
import signal

import numpy as np
import pytest

from bus_helpers import Processes, free_endpoint, json_line, wait_until
from conftest import require
from trackcore import kinematics
from trackcore.bus import Publisher, Subscriber, messages
from trackcore.bus import config as bus_config
from trackcore.formats import bvh

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
BROWSER_ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]
CLIP = "cmu_01_01.bvh"
FIGURE = "walker"
BACKGROUND = np.array([0.105, 0.118, 0.137])  # renderer.js clear colour
JOINT = np.array([0.98, 0.72, 0.25])  # main.js joint colour


class Session:
    """The processes of one viewer setup and the page looking at it."""

    def __init__(self, processes, env, motion):
        self.processes = processes
        self.env = env
        self.config = bus_config.load(env["TRACK_BUS_PUB"], env["TRACK_BUS_SUB"])
        self.motion = motion
        self.broker = self.viewer = self.page = None
        self.url = None

    def start_broker(self):
        self.broker = self.processes.start("bus", "--json")
        assert json_line(self.broker)["event"] == "ready"

    def start_viewer(self, port=0):
        self.viewer = self.processes.start("view", "--port", port, "--json")
        ready = json_line(self.viewer)
        assert ready["event"] == "ready" and ready["url"].startswith("http://127.0.0.1:")
        self.url = ready["url"]
        return ready

    @property
    def port(self):
        return int(self.url.rstrip("/").rsplit(":", 1)[1])

    def stats(self):
        return self.page.evaluate("window.trackViewer.stats")

    def wait(self, expression, timeout=15):
        """Wait until a JavaScript expression is truthy in the page."""
        self.page.wait_for_function(expression, timeout=timeout * 1000)

    def painted(self):
        """Return once the page has drawn two more animation frames (what changed is on the canvas)."""
        self.page.evaluate("new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)))")

    def frames_after(self, n, timeout=10):
        """Wait for a drawn frame of the walker numbered beyond ``n``; return its record."""
        self.wait(f"(window.trackViewer.stats.lastFrame['{FIGURE}'] || {{n: -1}}).n > {n}", timeout)
        return self.stats()["lastFrame"][FIGURE]


@pytest.fixture(scope="module")
def session(bvh_dir):
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright = None
    require(sync_playwright is not None, "the playwright package is not installed (pip install -e '.[test]')")
    require(os.access(CHROMIUM, os.X_OK), f"no Chromium at {CHROMIUM} (apt-get install chromium)")
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "TRACK_BUS_PUB": free_endpoint(), "TRACK_BUS_SUB": free_endpoint()}
    processes = Processes(env)
    clip = bvh_dir / CLIP
    running = Session(processes, env, bvh.read(clip))
    try:
        running.start_broker()
        running.start_viewer()
        player = processes.start("play", clip, "--loop", "--figure", FIGURE, "--json")
        assert json_line(player)["event"] == "ready"
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM, args=BROWSER_ARGS)
            try:
                running.page = browser.new_page(viewport={"width": 1000, "height": 640})
                errors = []
                running.page.on("pageerror", errors.append)
                running.page.goto(running.url)
                running.errors = errors
                yield running
            finally:
                browser.close()
    finally:
        processes.cleanup()


def decode_png(data):
    from matplotlib import image

    return image.imread(io.BytesIO(data), format="png")[..., :3]


def test_frames_arrive_and_are_drawn_with_the_newest_frame(session):
    first = session.frames_after(-1, timeout=20)
    before = session.stats()
    session.wait(f"window.trackViewer.stats.framesReceived >= {before['framesReceived'] + 20} && "
                 f"window.trackViewer.stats.framesDrawn >= {before['framesDrawn'] + 5}")
    after = session.stats()
    assert FIGURE in after["figures"]
    assert after["lastFrame"][FIGURE]["n"] > first["n"]
    assert after["framesDrawn"] <= after["framesReceived"]
    assert after["bus"] == "connected" and after["relay"] == "connected"
    assert after["rejected"] == 0 and session.errors == []
    line = session.page.inner_text("#status")
    for item in ("figures 1", "received", "drawn", "latency", "dropped", "bus connected", "viewer connected"):
        assert item in line, line
    assert f"play-{FIGURE}" in line and "bus" in line.split("nodes", 1)[1]


def test_the_page_poses_the_figure_like_python_kinematics(session):
    session.frames_after(-1, timeout=20)
    session.page.evaluate("window.trackViewer.setPaused(true)")
    try:
        session.painted()
        frame = session.stats()["lastFrame"][FIGURE]
        drawn = np.array(session.page.evaluate(f"window.trackViewer.worldPositions('{FIGURE}')"))
    finally:
        session.page.evaluate("window.trackViewer.setPaused(false)")
    hierarchy = session.motion.hierarchy
    _, values = session.motion.sequence.frames()
    expected = kinematics.positions(hierarchy, values[frame["n"] % len(values)], nodes=range(len(hierarchy)))[0]
    assert drawn.shape == expected.shape
    np.testing.assert_allclose(drawn, expected, atol=1e-6 * np.abs(expected).max())


def test_a_joint_moves_on_screen_between_two_frames(session):
    width, height = session.page.evaluate("[document.getElementById('scene').clientWidth, "
                                          "document.getElementById('scene').clientHeight]")
    first = session.frames_after(-1, timeout=20)
    hand = session.page.evaluate(f"window.trackViewer.screenPosition('{FIGURE}', 'LeftHand')")
    later = first
    for _ in range(30):  # the clip begins standing still: look further on until the hand has moved
        later = session.frames_after(later["n"] + 40)
        moved = session.page.evaluate(f"window.trackViewer.screenPosition('{FIGURE}', 'LeftHand')")
        if math.hypot(moved["x"] - hand["x"], moved["y"] - hand["y"]) > 1.0:
            break
    for point in (hand, moved):
        assert 0 <= point["x"] <= width and 0 <= point["y"] <= height
    assert later["n"] >= first["n"] + 40
    assert math.hypot(moved["x"] - hand["x"], moved["y"] - hand["y"]) > 1.0


def test_the_canvas_shows_the_figure_where_its_joints_project(session):
    session.frames_after(-1, timeout=20)
    session.page.evaluate("window.trackViewer.setPaused(true)")
    try:
        session.painted()
        canvas = session.page.locator("#scene")
        pixels = decode_png(canvas.screenshot())
        head = session.page.evaluate(f"window.trackViewer.screenPosition('{FIGURE}', 'Head')")
    finally:
        session.page.evaluate("window.trackViewer.setPaused(false)")
    background = np.all(np.abs(pixels - BACKGROUND) < 0.02, axis=-1)
    assert 0.02 < 1 - background.mean() < 0.9  # grid and figure drawn, yet not a full-screen smear
    ratio = pixels.shape[1] / session.page.evaluate("document.getElementById('scene').clientWidth")
    x, y = int(head["x"] * ratio), int(head["y"] * ratio)
    around = pixels[max(0, y - 2):y + 3, max(0, x - 2):x + 3].reshape(-1, 3)
    hue = around / np.maximum(around.sum(axis=-1, keepdims=True), 1e-6)  # shading changes brightness only
    joint = JOINT / JOINT.sum()
    assert np.abs(hue - joint).sum(axis=-1).min() < 0.05
    assert np.abs(BACKGROUND / BACKGROUND.sum() - joint).sum() > 0.2


def test_the_track_panel_draws_the_chosen_dofs(session):
    session.wait(f"(window.trackViewer.stats.lastFrame['{FIGURE}'] || {{received: 0}}).received > 240", 20)
    session.page.evaluate(f"window.trackViewer.chooseDofs('{FIGURE}', ['LeftUpLeg.Xrotation', 'LeftLeg.Xrotation'])")
    session.painted()
    assert session.page.eval_on_selector_all("#dofs option:checked", "options => options.map(o => o.text)") == [
        "LeftUpLeg.Xrotation", "LeftLeg.Xrotation"]
    pixels = decode_png(session.page.locator("#tracks").screenshot())[20:]  # below the legend
    for hex_colour in ("f4a259", "5bc0eb"):  # tracks.js colours of the first and second DOF
        colour = np.array([int(hex_colour[i:i + 2], 16) / 255 for i in (0, 2, 4)])
        assert (np.abs(pixels - colour).sum(axis=-1) < 0.2).sum() > 50, f"no curve of colour #{hex_colour}"


def test_following_keeps_the_figure_in_place_and_reset_fits_it(session):
    root = "Hips.Xrotation"  # the root joint's frame node (the NEUTRAL "Hips" stays at the origin)
    session.frames_after(-1, timeout=20)
    width = session.page.evaluate("document.getElementById('scene').clientWidth")
    assert session.page.input_value("#follow") == FIGURE
    for _ in range(3):
        session.frames_after(session.stats()["lastFrame"][FIGURE]["n"] + 30)
        x = session.page.evaluate(f"window.trackViewer.screenPosition('{FIGURE}', '{root}')")["x"]
        assert abs(x - width / 2) < 0.01 * width
    session.page.select_option("#follow", "")
    try:
        session.page.evaluate("window.trackViewer.setPaused(true)")
        session.page.mouse.move(box_centre(session)[0], box_centre(session)[1])
        session.page.mouse.down(button="right")
        session.page.mouse.move(box_centre(session)[0] - 200, box_centre(session)[1], steps=4)  # pan away
        session.page.mouse.up(button="right")
        away = session.page.evaluate(f"window.trackViewer.screenPosition('{FIGURE}', '{root}')")["x"]
        session.page.click("#reset")
        session.painted()
        fitted = session.page.evaluate(f"window.trackViewer.screenPosition('{FIGURE}', '{root}')")["x"]
    finally:
        session.page.evaluate("window.trackViewer.setPaused(false)")
        session.page.select_option("#follow", FIGURE)
    assert abs(away - width / 2) > 0.05 * width
    assert abs(fitted - width / 2) < 0.01 * width


def box_centre(session):
    box = session.page.locator("#scene").bounding_box()
    return box["x"] + box["width"] / 2, box["y"] + box["height"] / 2


def test_ctrl_drag_sends_trackball_input_and_plain_drags_and_the_wheel_move_the_camera(session):
    session.frames_after(-1, timeout=20)
    box = session.page.locator("#scene").bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    mouse, keyboard = session.page.mouse, session.page.keyboard
    with Subscriber(["input/trackball"], session.config) as listener, Publisher("witness", session.config) as witness:
        assert witness.wait_for_subscriber("input/trackball", 5)  # the broker has passed the subscription on
        keyboard.down("Control")
        mouse.move(cx, cy)
        mouse.down()
        mouse.move(cx + 120, cy - 60, steps=8)
        mouse.up()
        keyboard.up("Control")
        got = [m for m in listener.messages(2.0) if m.kind == "input"]
        assert got, "no input/trackball message on the bus after a Ctrl-drag"
        assert all(m["device"] == "trackball" and len(m["axes"]) == 6 for m in got)
        turned = np.array([m["axes"][3:] for m in got if m["kind"] == "motion"])
        assert np.abs(turned).sum() > 0
        assert session.stats()["inputSent"] >= len(got)

        session.page.evaluate("window.trackViewer.setPaused(true)")
        try:
            session.painted()
            before = session.page.evaluate(f"window.trackViewer.screenPosition('{FIGURE}', 'Head')")
            mouse.move(cx, cy)
            mouse.down()
            mouse.move(cx - 60, cy + 120, steps=6)
            mouse.up()
            session.painted()
            after = session.page.evaluate(f"window.trackViewer.screenPosition('{FIGURE}', 'Head')")
            feet = [session.page.evaluate(f"window.trackViewer.screenPosition('{FIGURE}', '{foot}')")
                    for foot in ("LeftFoot", "RightFoot")]
            for _ in range(3):
                mouse.wheel(0, -100)
            session.painted()
            closer = [session.page.evaluate(f"window.trackViewer.screenPosition('{FIGURE}', '{foot}')")
                      for foot in ("LeftFoot", "RightFoot")]
        finally:
            session.page.evaluate("window.trackViewer.setPaused(false)")
        assert math.hypot(after["x"] - before["x"], after["y"] - before["y"]) > 5
        apart = [math.hypot(a["x"] - b["x"], a["y"] - b["y"]) for a, b in (feet, closer)]
        assert apart[1] > 1.2 * apart[0]  # zoomed in: the feet are further apart on screen
        assert [m for m in listener.messages(0.5) if m.kind == "input"] == []


def probe_hierarchy():
    """A small figure with what the BVH clip lacks: a translational joint, an oblique axis, a FREE rest
    transform with a child, and a rigid FIGURE mesh."""
    from trackcore.hierarchy import ROTATIONAL, TRANSLATIONAL, Hierarchy, Node, NodeType

    turn = np.array([[np.cos(0.5), -np.sin(0.5), 0, 0.1], [np.sin(0.5), np.cos(0.5), 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    tetra = {"vertices": np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]),
             "faces": np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]])}
    return Hierarchy([
        Node("root", offset=(0, 0.5, 0)),
        Node("slide", NodeType.JOINT, "root", axis=(1, 0, 0), kind=TRANSLATIONAL),
        Node("turn", NodeType.JOINT, "slide", offset=(0, 0.3, 0), axis=(1, 1, 0), kind=ROTATIONAL),
        Node("arm", NodeType.NEUTRAL, "turn", offset=(0.4, 0, 0)),
        Node("target", NodeType.FREE, "arm", offset=(0, 0.2, 0), transform=turn),
        Node("tip", NodeType.NEUTRAL, "target", offset=(0.2, 0, 0)),
        Node("part", NodeType.FIGURE, "turn", mesh=tetra),
    ], name="probe", units="m")


def test_a_second_figure_with_free_nodes_published_keys_and_a_mesh(session):
    hierarchy = probe_hierarchy()
    skeleton = messages.skeleton("probe", hierarchy, 10.0)
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    faces = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]])
    with Publisher("probe", session.config) as publisher:
        assert publisher.wait_for_subscriber("skeleton/probe", 10)
        publisher.send("skeleton/probe", skeleton, retain=True)
        assert publisher.wait_for_subscriber("frame/probe", 10)
        publisher.send("meshdef/probe", messages.meshdef("probe", skeleton["layout"], vertices, faces), retain=True)
        assert publisher.wait_for_subscriber("mesh/probe", 10)
        session.wait("window.trackViewer.stats.figures.includes('probe')")
        for n in range(10):
            fields = messages.frame("probe", skeleton["layout"], n, n / 10, [n / 10, -n / 5])
            fields["keyed"] = bytes([n % 2 == 0, 0])
            publisher.send("frame/probe", fields)
            publisher.send("mesh/probe", messages.mesh("probe", n, n / 10, vertices * (1 + n / 10)))
            session.wait(f"(window.trackViewer.stats.lastFrame.probe || {{n: -1}}).n === {n}")  # one at a time
        session.wait("window.trackViewer.stats.meshesDrawn > 0")
    assert session.page.evaluate("window.trackViewer.keysShown('probe')") == 5
    drawn = np.array(session.page.evaluate("window.trackViewer.worldPositions('probe')"))
    expected = kinematics.positions(hierarchy, [0.9, -1.8], nodes=range(len(hierarchy)))[0]
    np.testing.assert_allclose(drawn, expected, atol=1e-9)
    parts = session.page.evaluate("window.trackViewer.parts('probe')")
    assert parts["free"] == ["target"] and parts["effectors"] == ["tip"] and parts["feet"] == []
    stats = session.stats()
    assert set(stats["figures"]) == {FIGURE, "probe"}
    assert stats["meshesReceived"] >= stats["meshesDrawn"] > 0
    assert stats["rejected"] == 0


def test_the_humanoid_is_drawn_with_its_heel_and_toe_effectors(session, humanoid):
    skeleton = messages.skeleton("humanoid", humanoid, 100.0)
    with Publisher("humanoid", session.config) as publisher:
        assert publisher.wait_for_subscriber("skeleton/humanoid", 10)
        publisher.send("skeleton/humanoid", skeleton, retain=True)
        session.wait("window.trackViewer.stats.figures.includes('humanoid')")
    parts = session.page.evaluate("window.trackViewer.parts('humanoid')")
    frames = [humanoid.nodes[g.frame].name for g in humanoid.groups]
    assert sorted(parts["joints"]) == sorted(frames)
    assert sorted(parts["feet"]) == ["l_heel", "l_toe_tip", "r_heel", "r_toe_tip"]
    assert sorted(parts["effectors"]) == sorted(["head_top", "l_hand", "r_hand", *parts["feet"]])
    assert parts["bones"] == sum(1 for n in humanoid.nodes if n.parent is not None and any(n.offset))


def test_the_page_decodes_every_msgpack_type_the_bus_can_carry(session):
    import base64

    import msgpack

    value = {"fixint": 5, "negative": -7, "u8": 200, "u16": 60000, "u32": 4_000_000_000, "u64": 2**53 - 1,
             "i8": -100, "i16": -30000, "i32": -2_000_000_000, "i64": -(2**53 - 1), "f64": 0.1, "nil": None,
             "yes": True, "no": False, "text": "é" * 40, "long": "x" * 70000, "list": list(range(20)),
             "nested": {f"k{i}": [i, {"deep": str(i)}] for i in range(20)}, "bin": bytes(range(256)) * 300}
    packed = [msgpack.packb(value, use_bin_type=True), msgpack.packb({"f32": 1.5}, use_single_float=True)]
    decoded, single = session.page.evaluate("""async (texts) => {
        const { decode } = await import('/static/msgpack.js');
        const values = texts.map((text) => decode(Uint8Array.from(atob(text), (c) => c.charCodeAt(0))));
        const bin = values[0].bin;
        values[0].bin = {length: bin.length, sum: bin.reduce((a, b) => a + b, 0)};
        return values;
    }""", [base64.b64encode(p).decode() for p in packed])
    assert decoded == {**value, "bin": {"length": 256 * 300, "sum": sum(range(256)) * 300}}
    assert single == {"f32": 1.5}


def test_the_page_reconnects_when_the_viewer_restarts(session):
    session.frames_after(-1, timeout=20)
    port = session.port
    assert session.processes.stop(session.viewer, signal.SIGTERM) == 0
    assert json_line(session.viewer)["event"] == "stopped"
    session.wait("window.trackViewer.stats.relay === 'reconnecting'", 5)
    session.start_viewer(port)
    session.wait("window.trackViewer.stats.relay === 'connected' && window.trackViewer.stats.connections >= 2")
    resumed = session.stats()["lastFrame"][FIGURE]["n"]
    assert session.frames_after(resumed + 10)["n"] > resumed


def test_the_page_keeps_going_when_the_broker_restarts(session):
    last = session.frames_after(-1, timeout=20)["n"]
    assert session.processes.stop(session.broker, signal.SIGTERM) == 0
    session.wait("window.trackViewer.stats.bus === 'down'", 10)
    stalled = session.stats()["lastFrame"][FIGURE]["n"]
    assert stalled >= last
    session.start_broker()
    session.wait("window.trackViewer.stats.bus === 'connected'", 15)
    assert session.frames_after(stalled + 10, timeout=15)["n"] > stalled
    assert wait_until(lambda: session.stats()["relay"] == "connected", 1)
