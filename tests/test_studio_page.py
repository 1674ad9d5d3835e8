"""The studio page in headless Chromium, driven by real pointer and keyboard events.

One `track studio` process and one browser serve every test of this module; each test opens
a fresh copy of the motion it needs through the page's Open field. The page is read only
through ``window.trackStudio`` (state, key and joint positions); every edit is made with the
mouse and the keyboard, and its result is compared with the `track` verbs and the core.
"""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from bus_helpers import json_line, receive_until
from conftest import require
from studio_helpers import assert_same_keys, keys, short_motion, sparse_motion, write
from trackcore import formats, kinematics, plugins
from trackcore.cli import main
from trackcore.sequence import dof_values

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
BROWSER_ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--disable-gpu-compositing",
                "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
                "--disable-quic"]
KNEE = "LeftLeg.Xrotation"


class Studio:
    """The page of one `track studio` process, with the few moves every test makes."""

    def __init__(self, page, folder, sources):
        self.page = page
        self.folder = folder
        self.sources = sources
        self.copies = 0
        self.errors = []
        self.dialogs = []
        page.on("pageerror", self.errors.append)
        page.on("dialog", self._dialog)
        self.answer = True

    def _dialog(self, dialog):
        self.dialogs.append((dialog.type, dialog.message))
        if dialog.type != "beforeunload":
            dialog.accept() if self.answer else dialog.dismiss()

    def state(self):
        return self.page.evaluate("window.trackStudio.state()")

    def wait(self, expression, timeout=20):
        self.page.wait_for_function(expression, timeout=timeout * 1000)

    def settled(self):
        """Wait until every request has its answer and the page has drawn it."""
        self.wait("window.trackStudio.state().idle")
        self.page.evaluate("new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)))")

    def open_copy(self, source):
        """Open a fresh copy of ``source`` (a name in ``sources``) through the Open field; return its path."""
        self.copies += 1
        path = self.folder / f"{source}-{self.copies}{self.sources[source].suffix}"
        shutil.copy(self.sources[source], path)
        self.page.keyboard.press("Escape")
        self.page.locator("body").press("Control+o")
        self.page.locator("#file-path").fill(path.name)
        self.page.locator("#file-path").press("Enter")
        self.wait(f"window.trackStudio.state().file === {str(path.name)!r} && window.trackStudio.state().idle")
        self.settled()
        return path

    def search(self, text):
        box = self.page.get_by_test_id("track-search")
        box.click()
        box.fill("")
        box.type(text)
        box.press("Enter")
        self.settled()

    def evaluate(self, dof, times, derivative=False):
        """The page's own evaluation of a track (what it draws) at ``times``."""
        return self.page.evaluate("([d, t, s]) => window.trackStudio.evaluate(d, t, s)",
                                  [dof, [float(t) for t in times], derivative])

    def key_at(self, dof, index):
        return self.page.evaluate(f"window.trackStudio.keyAt({dof!r}, {index})")

    def drag(self, start, end, steps=4, modifiers=()):
        mouse, keyboard = self.page.mouse, self.page.keyboard
        for key in modifiers:
            keyboard.down(key)
        mouse.move(*start)
        mouse.down()
        mouse.move(*end, steps=steps)
        mouse.up()
        for key in modifiers:
            keyboard.up(key)
        self.settled()

    def sequence(self, path):
        return formats.read(path).sequence


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium for every page of this module."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright = None
    require(sync_playwright is not None, "the playwright package is not installed (pip install -e '.[test]')")
    require(os.access(CHROMIUM, os.X_OK), f"no Chromium at {CHROMIUM} (apt-get install chromium)")
    with sync_playwright() as playwright:
        launched = playwright.chromium.launch(executable_path=CHROMIUM, args=BROWSER_ARGS)
        try:
            yield launched
        finally:
            launched.close()


def start_studio(browser, folder, sources, *args, env=None):
    """`track studio ARGS` in ``folder`` and a page on it; returns (process, Studio)."""
    import json

    process = subprocess.Popen([sys.executable, "-m", "trackcore.cli", "studio", *map(str, args), "--port", "0",
                                "--no-browser", "--json"], cwd=folder, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, env={**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})})
    line = process.stdout.readline()
    assert line, process.stderr.read().decode()
    page = browser.new_page(viewport={"width": 1150, "height": 760})
    running = Studio(page, folder, sources)
    page.goto(json.loads(line)["url"])
    running.wait("window.trackStudio.state().connected && window.trackStudio.stats.firstDrawMs !== null")
    return process, running


@pytest.fixture(scope="module")
def studio(browser, bvh_dir, tmp_path_factory):
    folder = tmp_path_factory.mktemp("studio-page")
    sources = {"sparse": write(folder / "sparse.trk", sparse_motion(bvh_dir)),
               "short": write(folder / "short.trk", short_motion(bvh_dir, 120)),
               "clip": write(folder / "clip.bvh", short_motion(bvh_dir, 600))}
    process, running = start_studio(browser, folder, sources, "sparse.trk")
    try:
        yield running
        assert running.errors == []
    finally:
        running.page.close()
        process.terminate()
        process.wait(10)


def decode_png(data):
    import io

    from matplotlib import image

    return image.imread(io.BytesIO(data), format="png")[..., :3]


STATE = {"file", "figure", "dofs", "selected", "key", "keys", "time", "playing", "undo", "redo", "dirty"}
TEST_IDS = ["track-search", "hierarchy", "curves", "dopesheet", "view3d", "undo", "redo", "save", "play", "compress",
            "compress-tolerance", "apply", "correct"]  # and "record" with --bus


def test_a_track_is_selected_by_search_by_the_hierarchy_and_by_picking_its_joint(studio):
    studio.open_copy("sparse")
    state = studio.state()
    assert STATE <= state.keys() and state["figure"] == "studio" and state["key"] is None
    assert state["dofs"] == formats.read(studio.sources["sparse"]).hierarchy.dofs
    assert all(studio.page.get_by_test_id(name).count() == 1 for name in TEST_IDS)
    nodes = studio.page.locator("#hierarchy .node")  # the node_3D tree, a glyph per node type
    assert nodes.and_(studio.page.locator(".type-NEUTRAL")).count() > 0
    assert nodes.and_(studio.page.locator(".type-JOINT")).count() == len(state["dofs"])
    studio.search("leftleg.x")
    assert studio.state()["selected"] == [KNEE]
    studio.search("rightupleg")
    assert studio.state()["selected"] == ["RightUpLeg.Zrotation", "RightUpLeg.Yrotation", "RightUpLeg.Xrotation"]
    studio.page.locator('[data-node="LeftFoot"]').click()
    studio.settled()
    assert studio.state()["selected"] == ["LeftFoot.Zrotation", "LeftFoot.Yrotation", "LeftFoot.Xrotation"]
    assert studio.page.locator('[data-node="LeftFoot.Xrotation"].selected').count() == 1
    head = studio.page.evaluate("window.trackStudio.jointAt('Head.Xrotation')")
    studio.page.mouse.click(head["x"], head["y"])
    studio.settled()
    assert studio.state()["selected"] == ["Head.Zrotation", "Head.Yrotation", "Head.Xrotation"]
    view = decode_png(studio.page.get_by_test_id("view3d").screenshot())
    box = studio.page.get_by_test_id("view3d").bounding_box()
    for node, lit in (("Head.Xrotation", True), ("LeftFoot.Xrotation", False)):  # the selection drawn in green
        at = studio.page.evaluate(f"window.trackStudio.jointAt({node!r})")
        x, y = round(at["x"] - box["x"]), round(at["y"] - box["y"])
        around = view[y - 3:y + 4, x - 3:x + 4].reshape(-1, 3)
        green = (around[:, 1] > around[:, 0] + 0.15) & (around[:, 1] > around[:, 2] + 0.15)
        assert green.any() == lit, node
    first = studio.key_at("Head.Xrotation", 0)
    assert first["x"] is not None  # selecting a track frames its whole curve
    last = studio.key_at("Head.Xrotation", studio.state()["keys"]["Head.Xrotation"] - 1)
    assert last["x"] is not None and last["x"] > first["x"]


def test_dragging_a_key_value_then_saving_changes_that_key_only(studio):
    path = studio.open_copy("sparse")
    studio.search("leftleg.x")
    index = 3
    key = studio.key_at(KNEE, index)
    assert scrub(studio, key["t"]) == key["t"]  # the play head on the key: the 3D view shows its value
    posed = np.array(studio.page.evaluate("window.trackStudio.worldPositions()"))
    studio.page.mouse.click(key["x"], key["y"])
    assert studio.state()["key"] == {"dof": KNEE, "index": index}
    box = studio.page.get_by_test_id("curves").bounding_box()
    towards = 50 if key["y"] < box["y"] + box["height"] / 2 else -50  # stay in view
    studio.drag((key["x"], key["y"]), (key["x"], key["y"] + towards))
    moved = studio.key_at(KNEE, index)
    reposed = np.array(studio.page.evaluate("window.trackStudio.worldPositions()"))
    assert moved["t"] == key["t"] and (moved["v"] - key["v"]) * towards < 0
    assert abs(moved["y"] - (key["y"] + towards)) < 1.5
    state = studio.state()
    assert state["dirty"] and state["undo"] == ["move key"]
    studio.page.get_by_test_id("save").click()
    studio.wait("!window.trackStudio.state().dirty")
    before, after = studio.sequence(studio.sources["sparse"]), studio.sequence(path)
    hierarchy = formats.read(path).hierarchy  # the edit shows in the 3D view at once: the core's pose of it
    expected = kinematics.positions(hierarchy, dof_values(hierarchy, after, [key["t"]]), nodes=range(len(hierarchy)))[0]
    np.testing.assert_allclose(reposed, expected, atol=1e-6 * np.abs(expected).max())
    assert np.abs(reposed - posed).max() > 1e-3 * np.abs(expected).max()
    pair = [studio.key_at(KNEE, i) for i in (4, 5)]  # a box around two keys selects them both
    top, bottom = min(k["y"] for k in pair) - 12, max(k["y"] for k in pair) + 12
    studio.drag((pair[0]["x"] - 6, top), (pair[1]["x"] + 6, bottom))
    assert studio.state()["selectedKeys"] == [{"dof": KNEE, "index": 4}, {"dof": KNEE, "index": 5}]
    assert after.names == before.names and np.array_equal(after.times, before.times)
    for name in before.names:
        old, new = keys(before, name), keys(after, name)
        if name != KNEE:
            assert all(np.array_equal(a, b) for a, b in zip(old, new)), name
            continue
        assert np.array_equal(old[0], new[0])
        changed = np.flatnonzero(old[1] != new[1])
        assert changed.tolist() == [index] and new[1][index] == pytest.approx(moved["v"], abs=1e-12)


def angle(a, b):
    return np.degrees(np.arctan2(b["y"] - a["y"], b["x"] - a["x"]))


def test_dragging_a_slope_handle_makes_the_key_free_with_the_slope_drawn(studio):
    path = studio.open_copy("sparse")
    studio.search("leftleg.x")
    key = studio.key_at(KNEE, 2)
    studio.page.mouse.click(key["x"], key["y"])
    studio.settled()
    handle = studio.page.evaluate("window.trackStudio.handleAt()")
    target = (handle["right"]["x"] + 5, handle["right"]["y"] - 35)
    studio.drag((handle["right"]["x"], handle["right"]["y"]), target)
    after = studio.key_at(KNEE, 2)
    drawn = studio.page.evaluate("window.trackStudio.handleAt()")
    assert after["mode"] == "free" and after["s"] != key["s"] and (after["v"], after["t"]) == (key["v"], key["t"])
    assert abs(angle(drawn["key"], drawn["right"]) - angle(drawn["key"], {"x": target[0], "y": target[1]})) < 1.5
    studio.page.locator("body").press("Control+s")
    studio.wait("!window.trackStudio.state().dirty")
    expected = formats.read(studio.sources["sparse"]).sequence
    from trackcore import edit

    assert_same_keys(studio.sequence(path), edit.set_slope(expected, key["t"], after["s"], [KNEE]))


def test_the_inspector_takes_t_v_and_s_as_numbers(studio):
    path = studio.open_copy("sparse")
    studio.search("leftleg.x")
    key, following = studio.key_at(KNEE, 3), studio.key_at(KNEE, 4)
    studio.page.mouse.click(key["x"], key["y"])
    to = round(key["t"] + 0.25 * (following["t"] - key["t"]), 4)
    for field, text in (("#key-t", repr(to)), ("#key-v", "12.5"), ("#key-s", "-30")):
        studio.page.locator(field).fill(text)
    studio.page.locator("#key-s").press("Enter")
    studio.settled()
    moved = studio.key_at(KNEE, 3)
    assert (moved["t"], moved["mode"]) == (to, "free") and studio.state()["undo"] == ["key t, v, s"]
    assert moved["v"] == pytest.approx(np.radians(12.5), abs=1e-12) and moved["s"] == pytest.approx(np.radians(-30))
    studio.page.get_by_test_id("save").click()
    studio.wait("!window.trackStudio.state().dirty")
    from trackcore import edit

    expected = edit.move_key(formats.read(studio.sources["sparse"]).sequence, key["t"], to, [KNEE])
    expected = edit.set_slope(edit.set_value(expected, to, moved["v"], [KNEE]), to, moved["s"], [KNEE])
    assert_same_keys(studio.sequence(path), expected)


def scrub(studio, t):
    """Click the curve editor's time ruler at time ``t`` (the play head goes there, on the frame grid)."""
    box = studio.page.get_by_test_id("curves").bounding_box()
    first, last = studio.key_at(KNEE, 0), studio.key_at(KNEE, studio.state()["keys"][KNEE] - 1)
    x = first["x"] + (t - first["t"]) / (last["t"] - first["t"]) * (last["x"] - first["x"])
    studio.page.mouse.click(x, box["y"] + 8)
    studio.settled()
    return studio.state()["time"]


def test_i_inserts_keys_on_the_curve_and_delete_removes_them(studio):
    path = studio.open_copy("sparse")
    studio.search("leftleg")
    names = studio.state()["selected"]
    before = studio.page.evaluate("window.trackStudio.tracks()")
    t0, t1 = before[KNEE]["t"][1], before[KNEE]["t"][2]
    at = scrub(studio, (t0 + t1) / 2)
    assert t0 < at < t1
    probe = list(np.linspace(t0, t1, 9))
    curve = studio.evaluate(KNEE, probe)
    studio.page.get_by_test_id("curves").press("i")
    studio.settled()
    after = studio.page.evaluate("window.trackStudio.tracks()")
    for name in names:
        assert len(after[name]["t"]) == len(before[name]["t"]) + 1 and at in after[name]["t"]
    np.testing.assert_allclose(studio.evaluate(KNEE, probe), curve, rtol=0, atol=1e-9)  # the key takes the curve's value and slope
    inserted = after[KNEE]["t"].index(at)
    key = studio.key_at(KNEE, inserted)
    studio.page.mouse.click(key["x"], key["y"])
    studio.page.get_by_test_id("curves").press("Delete")
    studio.settled()
    assert studio.state()["keys"][KNEE] == len(before[KNEE]["t"])
    assert studio.state()["undo"] == ["remove key", "insert keys (3)"]
    studio.page.get_by_test_id("save").click()
    studio.wait("!window.trackStudio.state().dirty")
    saved = studio.sequence(path)
    expected = formats.read(studio.sources["sparse"]).sequence
    from trackcore import edit

    expected = edit.remove_key(edit.insert_key(expected, at, names), at, [KNEE])
    assert_same_keys(saved, expected)


def test_all_six_slope_modes_from_the_panel(studio):
    path = studio.open_copy("sparse")
    studio.search("leftleg.x")
    from trackcore import edit

    expected = formats.read(studio.sources["sparse"]).sequence
    modes = ["cardinal", "clamped", "flat", "linear", "free", "stepped"]
    for index, mode in zip([2, 3, 4, 5, 6, 2], modes):  # keys 0 and 1 are a frame apart: too close to click
        key = studio.key_at(KNEE, index)
        studio.page.mouse.click(key["x"], key["y"])
        studio.page.locator(f'#modes button[data-mode="{mode}"]').click()
        studio.settled()
        assert studio.key_at(KNEE, index)["mode"] == mode
        expected = edit.set_mode(expected, key["t"], mode, [KNEE])
    assert studio.state()["undo"] == [f"slope mode {m}" for m in reversed(modes)]
    studio.page.get_by_test_id("save").click()
    studio.wait("!window.trackStudio.state().dirty")
    assert_same_keys(studio.sequence(path), expected)


def retimed(tmp_path, source, *options):
    out = tmp_path / "out.trk"
    assert main(["retime", str(source), str(out), *map(str, options)]) == 0
    return formats.read(out).sequence


def dope_key(studio, dof, index):
    return studio.page.evaluate(f"window.trackStudio.dopeKeyAt({'null' if dof is None else repr(dof)}, {index})")


def test_dragging_key_times_equals_track_retime_single_shift_and_squeeze_stretch(studio, tmp_path):
    dope = studio.page.get_by_test_id("dopesheet")
    for mode, side in (("single", None), ("shift", "after"), ("shift", "before"), ("squeeze-stretch", None)):
        path = studio.open_copy("sparse")
        studio.search("leftleg.x")
        dof = KNEE if mode == "single" else None
        if dof is None:
            box = dope.bounding_box()
            studio.page.mouse.move(box["x"] + 300, box["y"] + 60)
            studio.page.mouse.wheel(0, -3000)  # scroll up to the time base row
            studio.settled()
        index = 3 if mode == "single" else 4
        key = dope_key(studio, dof, index)
        left, right = dope_key(studio, dof, index - 1), dope_key(studio, dof, index + 1)
        options = []
        modifiers = ()
        if mode == "squeeze-stretch":
            for mark, neighbour in (("[", dope_key(studio, None, 1)), ("]", dope_key(studio, None, index + 3))):
                beside = dope_key(studio, None, 2 if mark == "[" else index + 2)
                studio.page.mouse.click((neighbour["x"] + beside["x"]) / 2, box["y"] + 10)
                dope.press(mark)
            marks = studio.state()["marks"]
            assert marks["left"] < key["t"] < marks["right"]
            options = ["--left", repr(marks["left"]), "--right", repr(marks["right"])]
            target = (key["x"] + right["x"]) / 2
        elif mode == "shift":  # Shift: with the keys after it; Ctrl-Shift: with those before it
            modifiers = ("Shift",) if side == "after" else ("Control", "Shift")
            options = ["--side", side]
            target = (key["x"] + (right if side == "after" else left)["x"]) / 2
        else:
            target = (key["x"] + left["x"]) / 2
        studio.drag((key["x"], key["y"]), (target, key["y"]), modifiers=modifiers)
        to = dope_key(studio, dof, index)["t"]
        assert to != key["t"] and studio.state()["undo"] == [f"retime {mode}"]
        studio.page.get_by_test_id("save").click()
        studio.wait("!window.trackStudio.state().dirty")
        options += ["--dofs", KNEE] if dof else []
        expected = retimed(tmp_path, studio.sources["sparse"], "--mode", mode, "--at", repr(key["t"]), "--to", repr(to),
                           *options)
        assert_same_keys(studio.sequence(path), expected)
        dope.press("\\")


def test_compress_and_correct_from_the_panel_equal_the_verbs(studio, tmp_path):
    page = studio.page
    path = studio.open_copy("short")
    page.get_by_test_id("compress-tolerance").fill("1%")
    page.get_by_test_id("compress").click()
    studio.wait("!document.getElementById('apply').disabled")
    preview = page.inner_text("#pending")
    assert "keys kept" in preview and "largest error" in preview and "joint positions" in preview
    assert not studio.state()["dirty"]  # a preview changes nothing
    page.get_by_test_id("apply").click()
    studio.wait("window.trackStudio.state().dirty")
    studio.settled()
    original = formats.read(studio.sources["short"]).sequence
    shown = page.evaluate("window.trackStudio.tracks()")
    drawn_under = [name for name, track in shown.items() if "o" in track]
    assert drawn_under and all(len(shown[n]["t"]) < 120 for n in drawn_under)
    for name in drawn_under:  # the original samples drawn under the compressed track
        assert shown[name]["o"]["v"] == original.channels[name].values.tolist()
    page.get_by_test_id("save").click()
    studio.wait("!window.trackStudio.state().dirty")
    assert main(["compress", str(studio.sources["short"]), str(tmp_path / "c.trk"), "--tolerance", "1%"]) == 0
    assert_same_keys(studio.sequence(path), formats.read(tmp_path / "c.trk").sequence)

    path = studio.open_copy("short")
    page.locator("#add-floor").click()
    page.locator('.constraint[data-kind="floor"] input[data-field="height"]').fill("1.5")
    page.locator("#pick-effectors").click()  # the effectors picked in the 3D view
    for node in ("LeftFoot.Xrotation", "LeftToeBase.end"):
        where = page.evaluate(f"window.trackStudio.jointAt({node!r})")
        page.mouse.click(where["x"], where["y"])
    page.locator("#pick-effectors").click()
    assert page.input_value("#effectors") == "LeftFoot, LeftToeBase.end"
    page.locator("#thickness").fill("0.5")
    page.get_by_test_id("correct").click()
    studio.wait("!document.getElementById('apply').disabled")
    preview = page.inner_text("#pending")
    assert "before:" in preview and "after: 0 violating frames" in preview
    page.get_by_test_id("apply").click()
    studio.wait("window.trackStudio.state().dirty")
    studio.settled()
    page.get_by_test_id("save").click()
    studio.wait("!window.trackStudio.state().dirty")
    assert main(["correct", str(studio.sources["short"]), str(tmp_path / "k.trk"), "--floor", "1.5", "--thickness",
                 "0.5", "--effectors", "LeftFoot,LeftToeBase.end"]) == 0
    assert_same_keys(studio.sequence(path), formats.read(tmp_path / "k.trk").sequence)
    page.locator('.constraint[data-kind="floor"] button:has-text("×")').click()


def open_section(page, title):
    """Unfold a closed section of the tool panel by its summary (a person's click)."""
    section = page.locator("details", has=page.locator("summary", has_text=title))
    if section.get_attribute("open") is None:
        section.locator("summary").click()


def saved_after(studio, path, label):
    """Wait for the edit ``label`` to be the newest step, save with the button; the saved sequence."""
    studio.wait(f"window.trackStudio.state().undo[0] === {label!r} && window.trackStudio.state().idle")
    studio.page.get_by_test_id("save").click()
    studio.wait("!window.trackStudio.state().dirty")
    return studio.sequence(path)


def test_euler_filter_retime_by_numbers_concat_and_blend_from_the_panel_equal_the_verbs(studio, tmp_path):
    from trackcore.euler import euler_filter

    page, source, second = studio.page, studio.sources["sparse"], studio.sources["short"]
    path = studio.open_copy("sparse")
    open_section(page, "Euler filter")
    page.locator("#euler").click()
    expected = formats.read(source)
    assert_same_keys(saved_after(studio, path, "Euler filter"), euler_filter(expected.sequence, expected.hierarchy))

    path = studio.open_copy("sparse")
    at, after = (dope_key(studio, None, i)["t"] for i in (4, 5))
    to = round(at + 0.4 * (after - at), 4)
    open_section(page, "Retime")
    page.select_option("#retime-mode", "shift")
    page.locator("#retime-at").fill(repr(at))
    page.locator("#retime-to").fill(repr(to))
    page.select_option("#retime-side", "after")
    page.locator("#retime").click()
    expected = retimed(tmp_path, source, "--mode", "shift", "--at", repr(at), "--to", repr(to), "--side", "after")
    assert_same_keys(saved_after(studio, path, "retime shift"), expected)

    open_section(page, "Concat and blend")
    for tool, options in (("concat", ["--mode", "relative", "--delay", "0.1"]), ("blend", ["--overlap", "1.0:1.5"])):
        path = studio.open_copy("sparse")
        page.locator("#second-file").fill(second.name)
        page.select_option("#compose-mode", "relative" if tool == "concat" else "absolute")
        if tool == "concat":
            page.locator("#delay").fill("0.1")
        else:
            page.locator("#blend-start").fill("1.0")
            page.locator("#blend-end").fill("1.5")
        page.locator(f"#{tool}").click()
        label = "concat relative" if tool == "concat" else "blend absolute"
        out = tmp_path / f"{tool}.trk"
        assert main([tool, str(source), str(second), str(out), *options]) == 0
        assert_same_keys(saved_after(studio, path, label), formats.read(out).sequence)


def test_planes_spheres_and_cylinders_by_numbers_or_placed_in_the_view_correct_as_the_verb(studio, tmp_path):
    page = studio.page
    path = studio.open_copy("short")
    for kind in ("plane", "sphere", "cylinder"):
        page.locator(f"#add-{kind}").click()
    plane, sphere, cylinder = (page.locator(f'.constraint[data-kind="{k}"]') for k in ("plane", "sphere", "cylinder"))
    for field, values in (("point", ["0", "1.5", "0"]), ("normal", ["0", "1", "0"])):
        for box, value in zip(plane.locator(f'input[data-field="{field}"]').all(), values):
            box.fill(value)
    sphere.locator("button", has_text="place").click()  # then a click on the left foot in the 3D view
    foot = page.evaluate("window.trackStudio.jointAt('LeftFoot.Xrotation')")
    page.mouse.click(foot["x"], foot["y"])
    centre = [box.input_value() for box in sphere.locator('input[data-field="center"]').all()]
    expected_centre = np.array(page.evaluate("window.trackStudio.worldPositions()"))[
        formats.read(path).hierarchy.index("LeftFoot.Xrotation")]
    np.testing.assert_allclose([float(c) for c in centre], expected_centre, rtol=1e-5, atol=1e-5)
    sphere.locator('input[data-field="radius"]').fill("1.5")
    for field, values in (("point", ["100", "0", "100"]), ("axis", ["0", "1", "0"]), ("radius", ["1"])):
        for box, value in zip(cylinder.locator(f'input[data-field="{field}"]').all(), values):
            box.fill(value)
    page.locator("#effectors").fill("LeftFoot, LeftToeBase.end")
    page.locator("#thickness").fill("0.5")
    page.get_by_test_id("correct").click()
    studio.wait("!document.getElementById('apply').disabled")
    assert "before:" in page.inner_text("#pending") and "after: 0 violating frames" in page.inner_text("#pending")
    page.get_by_test_id("apply").click()
    studio.wait("window.trackStudio.state().dirty")
    saved = saved_after(studio, path, studio.state()["undo"][0])
    out = tmp_path / "k.trk"
    assert main(["correct", str(studio.sources["short"]), str(out), "--plane", "0,1.5,0,0,1,0",
                 "--sphere", ",".join(centre) + ",1.5", "--cylinder", "100,0,100,0,1,0,1", "--thickness", "0.5",
                 "--effectors", "LeftFoot,LeftToeBase.end"]) == 0
    assert_same_keys(saved, formats.read(out).sequence)
    for row in (plane, sphere, cylinder):
        row.locator('button:has-text("×")').click()


def random_edit(studio, rng):
    """One edit by pointer and keyboard: a key's value or time, a slope handle, a slope mode, insert, remove."""
    page, state = studio.page, studio.state()
    count = state["keys"][KNEE]
    index = int(rng.integers(2, count - 1))  # keys 0 and 1 are a frame apart
    key = studio.key_at(KNEE, index)
    box = page.get_by_test_id("curves").bounding_box()
    kind = rng.choice(["value", "time", "slope", "mode", "insert"] + (["remove"] if count > 5 else []))
    if kind in ("value", "time"):
        dy = float(rng.uniform(10, 40)) * (1 if key["y"] < box["y"] + box["height"] / 2 else -1)
        dx = float(rng.uniform(-6, 6)) if kind == "time" else 0.0
        studio.drag((key["x"], key["y"]), (key["x"] + dx, key["y"] + dy), modifiers=("Control",) if dx else ())
    elif kind == "slope":
        page.mouse.click(key["x"], key["y"])
        studio.settled()
        end = page.evaluate("window.trackStudio.handleAt()")["right"]
        studio.drag((end["x"], end["y"]), (end["x"], end["y"] + float(rng.uniform(-30, 30))))
    elif kind == "mode":
        page.mouse.click(key["x"], key["y"])
        page.locator(f'#modes button[data-mode="{rng.choice(["clamped", "flat", "linear", "stepped"])}"]').click()
    elif kind == "insert":
        t = studio.page.evaluate("window.trackStudio.tracks()")[KNEE]["t"]
        scrub(studio, (t[index] + t[index + 1]) / 2)
        page.get_by_test_id("curves").press("i")
    else:
        page.mouse.click(key["x"], key["y"])
        page.get_by_test_id("curves").press("Delete")
    studio.settled()
    return kind


def test_twenty_random_edits_then_twenty_undos_give_back_the_original_and_redo_replays_them(studio):
    path = studio.open_copy("sparse")
    studio.search("leftleg.x")
    original = studio.page.evaluate("window.trackStudio.tracks()")
    rng = np.random.default_rng(12)
    done = []
    while len(studio.state()["undo"]) < 20:
        done.append(random_edit(studio, rng))
    edited = studio.page.evaluate("window.trackStudio.tracks()")
    assert edited != original and len(studio.state()["undo"]) == 20
    for _ in range(20):
        studio.page.get_by_test_id("curves").press("Control+z")
    studio.settled()
    state = studio.state()
    assert state["undo"] == [] and len(state["redo"]) == 20 and not state["dirty"]
    assert studio.page.evaluate("window.trackStudio.tracks()") == original
    for _ in range(20):
        studio.page.get_by_test_id("curves").press("Control+Shift+z")
    studio.settled()
    assert studio.page.evaluate("window.trackStudio.tracks()") == edited and studio.state()["redo"] == []
    studio.page.get_by_test_id("undo").click()
    studio.page.get_by_test_id("redo").click()
    studio.settled()
    assert studio.page.evaluate("window.trackStudio.tracks()") == edited
    history = studio.page.locator("#history li")  # the history shown: a click goes to any step
    assert history.count() == 21 and history.nth(20).get_attribute("class") == "current"
    history.nth(0).click()
    studio.settled()
    assert studio.page.evaluate("window.trackStudio.tracks()") == original
    assert history.nth(0).get_attribute("class") == "current"
    studio.page.get_by_test_id("curves").press("Control+y")  # Ctrl+Y redoes too
    studio.settled()
    assert studio.state()["position"] == 1
    history.nth(20).click()
    studio.settled()
    assert studio.page.evaluate("window.trackStudio.tracks()") == edited
    studio.page.locator("body").press("Control+s")
    studio.wait("!window.trackStudio.state().dirty")
    saved = studio.sequence(path)
    for name, track in edited.items():
        assert keys(saved, name)[0].tolist() == track["t"] and keys(saved, name)[1].tolist() == track["v"]


def test_playback_runs_from_the_clock_at_its_speed_and_loops_and_save_as_changes_format(studio):
    path = studio.open_copy("clip")  # a BVH file, 5 s
    page = studio.page
    assert studio.state()["file"] == path.name
    assert scrub_dope(studio, 0.0) == 0.0
    page.get_by_test_id("curves").press(" ")
    studio.wait("window.trackStudio.state().playing")

    def sample():  # the play head and the clock of one drawing (the rAF timestamp it was computed at)
        return page.evaluate("new Promise((done) => requestAnimationFrame((now) => "
                             "done([window.trackStudio.state().time, now / 1000])))")

    def after(clock, seconds):  # the page's clock past ``clock`` by ``seconds``
        studio.wait(f"performance.now() / 1000 > {clock + seconds}")

    t0, c0 = sample()
    after(c0, 1.0)
    t1, c1 = sample()
    page.select_option("#speed", "2")
    t2, c2 = sample()
    after(c2, 0.7)
    t3, c3 = sample()
    assert c1 - c0 > 0.9 and t1 - t0 == pytest.approx(c1 - c0, rel=1e-6)  # real time, from the clock
    assert t3 - t2 == pytest.approx(2 * (c3 - c2), rel=1e-6)  # twice as fast
    studio.wait("window.trackStudio.state().time < 1.0", 15)  # past the end, back to the start: it loops
    page.get_by_test_id("curves").press(" ")
    studio.wait("!window.trackStudio.state().playing")
    held = studio.state()["time"]
    page.evaluate(FRAMES, 10)  # ten drawings, each of which would have moved a playing head
    assert studio.state()["time"] == held
    motion = formats.read(path)  # the 3D view shows the pose at the play head
    expected = kinematics.positions(motion.hierarchy, dof_values(motion.hierarchy, motion.sequence, [held]),
                                    nodes=range(len(motion.hierarchy)))[0]
    np.testing.assert_allclose(page.evaluate("window.trackStudio.worldPositions()"), expected,
                               atol=1e-6 * np.abs(expected).max())
    for pane, where in (("curves-pane", "curvesX"), ("dope-pane", "dopeX")):  # the play heads drawn at its time
        head = page.locator(f"#{pane} .playhead").bounding_box()
        assert abs(head["x"] + head["width"] / 2 - page.evaluate(f"window.trackStudio.{where}({held})")) < 1.0, pane
    page.locator("body").press("Control+Shift+s")
    page.locator("#file-path").fill("clip-copy.trk")
    page.locator("#file-path").press("Enter")
    studio.wait("window.trackStudio.state().file === 'clip-copy.trk'")
    assert_same_keys(studio.sequence(studio.folder / "clip-copy.trk"), studio.sequence(path))


FRAMES = """(count) => new Promise((done) => {
  let n = 0;
  const step = () => (++n >= count ? done() : requestAnimationFrame(step));
  requestAnimationFrame(step);
})"""


def test_the_page_draws_what_the_core_computes(studio):
    path = studio.open_copy("sparse")
    motion = formats.read(path)
    sequence = motion.sequence
    times = list(np.linspace(sequence.start - 0.1, sequence.end + 0.1, 97))
    for name in (KNEE, "Hips.Yposition", "RightArm.Zrotation"):
        track = sequence.track(name)
        for derivative in (False, True):
            drawn = studio.evaluate(name, times, derivative)
            expected = track.derivative(times) if derivative else track(times)
            np.testing.assert_allclose(drawn, expected, rtol=1e-9, atol=1e-9 * (1 + np.abs(expected).max()))
    at = scrub(studio, 0.8)
    drawn = np.array(studio.page.evaluate("window.trackStudio.worldPositions()"))
    hierarchy = motion.hierarchy
    expected = kinematics.positions(hierarchy, dof_values(hierarchy, sequence, [at]), nodes=range(len(hierarchy)))[0]
    np.testing.assert_allclose(drawn, expected, atol=1e-6 * np.abs(expected).max())


PIXELS = """([x, y]) => {
  const canvas = document.getElementById('curves'), ratio = window.devicePixelRatio || 1;
  const box = canvas.getBoundingClientRect();
  const at = [Math.round((x - box.left) * ratio) - 2, Math.round((y - box.top) * ratio) - 2];
  return Array.from(canvas.getContext('2d').getImageData(at[0], at[1], 5, 5).data);
}"""
FIRST_COLOR, SECOND_COLOR = (0xF4, 0xA2, 0x59), (0x5B, 0xC0, 0xEB)  # the curve editor's first two colours


def drawn_at(studio, point, color=FIRST_COLOR):
    """True if the curve editor's canvas shows ``color`` within 2 pixels of the page point."""
    pixels = np.array(studio.page.evaluate(PIXELS, [point["x"], point["y"]])).reshape(-1, 4)[:, :3]
    return bool((np.abs(pixels - np.array(color)).sum(axis=1) < 40).any())


def test_the_curve_editor_draws_values_and_slopes_on_demand_and_zooms_and_pans(studio):
    page = studio.page
    studio.open_copy("sparse")
    studio.search("leftleg.x")
    before = [studio.key_at(KNEE, i) for i in (2, 3, 4)]
    t = (before[1]["t"] + before[2]["t"]) / 2
    assert drawn_at(studio, page.evaluate(f"window.trackStudio.curveAt({KNEE!r}, {t})"))
    assert page.evaluate(f"window.trackStudio.curveAt({KNEE!r}, {t}, true)") is None
    page.locator("#show-slopes").check()  # the slope curve on demand, under the values
    studio.settled()
    value, slope = (page.evaluate(f"window.trackStudio.curveAt({KNEE!r}, {t}, {s})") for s in ("false", "true"))
    assert slope["y"] > value["y"] + 20 and drawn_at(studio, slope) and drawn_at(studio, value)
    page.locator("#show-slopes").uncheck()
    studio.settled()
    other = "RightLeg.Xrotation"  # Ctrl-click in the track list: a second track, overlaid in its own colour
    page.get_by_test_id("track-search").fill("leg.x")
    page.locator(f'#track-list .track[data-dof="{other}"]').click(modifiers=["Control"])
    studio.settled()
    assert studio.state()["selected"] == [KNEE, other]
    span = studio.key_at(KNEE, 0)["t"], studio.key_at(KNEE, studio.state()["keys"][KNEE] - 1)["t"]
    points = {name: [page.evaluate(f"window.trackStudio.curveAt({name!r}, {u})") for u in np.linspace(*span, 41)[1:-1]]
              for name in (KNEE, other)}
    apart = max(range(39), key=lambda i: abs(points[KNEE][i]["y"] - points[other][i]["y"]))  # where they part most
    for name, color in ((KNEE, FIRST_COLOR), (other, SECOND_COLOR)):
        assert drawn_at(studio, points[name][apart], color), name
    page.locator(f'#track-list .track[data-dof="{other}"]').click(modifiers=["Control"])
    studio.settled()
    assert studio.state()["selected"] == [KNEE]
    before = [studio.key_at(KNEE, i) for i in (2, 3, 4)]

    curves = page.get_by_test_id("curves")
    page.mouse.move(before[1]["x"], before[1]["y"])
    for _ in range(3):
        page.mouse.wheel(0, -100)  # zoom in time about the pointer (a notch: 16 %)
    studio.settled()
    zoomed = [studio.key_at(KNEE, i) for i in (2, 3, 4)]
    assert abs(zoomed[1]["x"] - before[1]["x"]) < 2 and zoomed[1]["y"] == pytest.approx(before[1]["y"], abs=0.5)
    assert zoomed[2]["x"] - zoomed[0]["x"] > 1.2 * (before[2]["x"] - before[0]["x"])
    page.keyboard.down("Shift")
    for _ in range(3):
        page.mouse.wheel(0, -100)  # Shift: zoom in value
    page.keyboard.up("Shift")
    studio.settled()
    tall = [studio.key_at(KNEE, i) for i in (2, 3, 4)]
    assert [k["x"] for k in tall] == pytest.approx([k["x"] for k in zoomed], abs=0.5)
    assert abs(tall[2]["y"] - tall[0]["y"]) > 1.2 * abs(zoomed[2]["y"] - zoomed[0]["y"])
    page.mouse.move(tall[1]["x"], tall[1]["y"])
    page.mouse.down(button="right")  # right-drag pans in time and value
    page.mouse.move(tall[1]["x"] - 40, tall[1]["y"] + 15, steps=4)
    page.mouse.up(button="right")
    studio.settled()
    panned = studio.key_at(KNEE, 3)
    assert panned["x"] == pytest.approx(tall[1]["x"] - 40, abs=1.5) and panned["y"] == pytest.approx(tall[1]["y"] + 15,
                                                                                                      abs=1.5)
    curves.press("Home")  # frames the whole curve again
    studio.settled()
    assert studio.key_at(KNEE, 0)["x"] is not None and studio.key_at(KNEE, studio.state()["keys"][KNEE] - 1)["x"]


def test_closing_with_unsaved_changes_asks_first(studio):
    """Closing the tab (the browser's close, which runs beforeunload) asks when there are unsaved changes, and
    only then: the person may stay; once they leave, the server still holds the edit. (The page is one of a
    context of its own: Playwright closes a page of browser.new_page() with its context, without asking.)"""
    studio.open_copy("sparse")
    asked, answer = [], {"stay": True}
    context = studio.page.context.browser.new_context()

    def opened():
        page = context.new_page()
        page.on("dialog", lambda dialog: (asked.append(dialog.type),
                                          dialog.dismiss() if answer["stay"] else dialog.accept()))
        page.goto(studio.page.url)
        page.wait_for_function("window.trackStudio.state().connected && window.trackStudio.state().file !== null")
        page.get_by_test_id("track-search").click()  # Chromium asks only on a page a person has used
        return page

    page = opened()
    with page.expect_event("close", timeout=10_000):
        page.close(run_before_unload=True)  # nothing unsaved: it closes without a question
    assert asked == []
    page = opened()
    page.get_by_test_id("track-search").fill("leftleg.x")
    page.get_by_test_id("track-search").press("Enter")
    page.wait_for_function("(window.trackStudio.keyAt('LeftLeg.Xrotation', 2) || {}).x")
    key = page.evaluate(f"window.trackStudio.keyAt({KNEE!r}, 2)")
    page.mouse.click(key["x"], key["y"])
    page.get_by_test_id("curves").press("Delete")
    page.wait_for_function("window.trackStudio.state().dirty")
    with page.expect_event("dialog", timeout=10_000):
        page.close(run_before_unload=True)
    assert asked == ["beforeunload"] and page.evaluate("window.trackStudio.state().dirty")  # the person stayed
    answer["stay"] = False
    with page.expect_event("close", timeout=10_000):
        page.close(run_before_unload=True)
    assert asked == ["beforeunload"] * 2 and page.is_closed()
    context.close()
    studio.wait("window.trackStudio.state().dirty")  # the first page sees the same unsaved edit


# -- live on the bus -------------------------------------------------------------------------------------

DEVICES = "[daemon]\nhid = false\nstartup_delay = 0.05\nscan_interval = 0.2\n[defaults]\ndead_zone = 0\n"


@pytest.fixture(scope="module")
def live(browser, tmp_path_factory):
    """A broker, `track studio --bus` (the humanoid, no file) and its page; yields (studio, processes, config)."""
    from bus_helpers import Processes, free_endpoint
    from trackcore.bus import config as bus_config

    folder = tmp_path_factory.mktemp("studio-live")
    env = {"TRACK_BUS_PUB": free_endpoint(), "TRACK_BUS_SUB": free_endpoint()}
    processes = Processes({**os.environ, "PYTHONUNBUFFERED": "1", **env})
    try:
        assert json_line(processes.start("bus", "--json"))["event"] == "ready"
        process, running = start_studio(browser, folder, {}, "--bus", env=env)
        running.wait("window.trackStudio.state().connected && !document.getElementById('live-box').hidden")
        yield running, processes, bus_config.load(env["TRACK_BUS_PUB"], env["TRACK_BUS_SUB"]), folder
        assert running.errors == []
        running.page.close()
        process.terminate()
        process.wait(10)
    finally:
        processes.cleanup()


def wait_for_live_figure(studio, name):
    studio.wait(f"window.trackStudio.live({name!r}) !== null && "
                f"[...document.querySelectorAll('#live-figure option')].some((o) => o.value === {name!r})")
    studio.page.select_option("#live-figure", name)


def test_record_a_walk_from_track_run_walking_and_drive_it_with_the_sliders(live, humanoid):
    studio, processes, config, folder = live
    runner = processes.start("run", "walking", "--rate", "50", "--record", folder / "published.trk", "--json")
    assert json_line(runner, 30)["event"] == "ready"
    wait_for_live_figure(studio, "walking")
    record = studio.page.get_by_test_id("record")
    assert record.count() == 1
    record.click()
    studio.wait("/Stop \\((\\d{2,}) frames/.test(document.getElementById('record').textContent) && "
                "Number(document.getElementById('record').textContent.match(/(\\d+) frames/)[1]) >= 60", 30)
    params = {p.name: p for p in plugins.generators()["walking"].params}
    sliders = studio.page.locator("#walking-controls input[type=range]")
    names = [sliders.nth(i).get_attribute("data-param") for i in range(sliders.count())]
    assert sorted(names) == sorted(["rv", "step_length", *(n for n in params if n.endswith(("_gain", "_offset")))])
    with listening(studio, ["control/walking", "heartbeat/walking"], config) as controls:
        sent, moved = [], {}
        for name in names:  # the velocity by the keyboard, every personification parameter by the pointer
            slider, param = studio.page.locator(f'#walking-controls input[data-param="{name}"]'), params[name]
            if name == "rv":
                slider.focus()
                for _ in range(5):
                    slider.press("ArrowRight")
            else:
                size = slider.bounding_box()
                slider.click(position={"x": 0.75 * size["width"], "y": size["height"] / 2})
            moved[name] = float(slider.input_value())
            assert moved[name] - param.default > 0.02 * (param.high - param.low), name  # moved up from its default

        def all_sent():  # each slider's control/walking message, with the value it shows
            sent.extend(m for m in controls.messages(0.1) if m.kind == "control")
            return all({name: pytest.approx(value)} in [m["set"] for m in sent] for name, value in moved.items())

        assert wait_until(all_sent, 10), (moved, [m["set"] for m in sent])
        beats = []  # the runner took every change: two of its heartbeats after the last one, none refused

        def beaten():
            beats.extend(m for m in controls.messages(0.1) if m.kind == "heartbeat" and m["node"] == "walking")
            return len(beats) >= 2

        assert wait_until(beaten, 10)
    assert [beat["stats"]["refused"] for beat in beats] == [0] * len(beats)
    record.click()
    studio.wait("window.trackStudio.state().undo.length === 1 && window.trackStudio.state().idle")
    label = studio.state()["undo"][0]
    assert label.startswith("record walking ") and label.endswith(" s")
    assert processes.stop(runner, 2) == 0  # SIGINT: the runner writes what it published
    while json_line(runner, 20)["event"] != "done":  # (a loaded machine may have had it say it was behind)
        pass
    published = formats.read(folder / "published.trk").sequence
    taken = studio.page.evaluate("window.trackStudio.tracks()")
    assert sorted(taken) == sorted(humanoid.dofs)
    frames = published.sample(published.times)
    keyed = np.array([taken[name]["v"] for name in published.names]).T
    first = int(np.flatnonzero(np.all(frames == keyed[0], axis=1))[0])  # where the take began
    np.testing.assert_array_equal(keyed, frames[first:first + len(keyed)])  # every frame, exactly
    times = np.array(taken["l_knee.flexion"]["t"])
    np.testing.assert_allclose(times, published.times[first:first + len(times)] - published.times[first], atol=1e-9)
    assert {m for name in taken for m in taken[name]["m"]} == {4}  # FREE: the published velocities

    with listening(studio, ["frame/studio"], config) as frames_seen:
        at = scrub_dope(studio, 0.5)
        heard = []
        assert receive_until(frames_seen, heard, lambda m: m.kind == "frame" and m["t"] == at, 10), \
            "the play head published no frame/studio at its time"
    last = [m for m in heard if m.kind == "frame" and m["t"] == at][-1]
    from trackcore.bus import messages

    studio.page.locator("body").press("Control+Shift+s")
    studio.page.locator("#file-path").fill("recorded.trk")
    studio.page.locator("#file-path").press("Enter")
    studio.wait("window.trackStudio.state().file === 'recorded.trk' && !window.trackStudio.state().dirty")
    saved = formats.read(folder / "recorded.trk")
    assert last["t"] == at
    np.testing.assert_array_equal(messages.values_of(last), dof_values(saved.hierarchy, saved.sequence, [at])[0])


def scrub_dope(studio, t):
    """Click the dope sheet's time ruler at ``t``; returns the play head's time (on the frame grid)."""
    x = studio.page.evaluate(f"window.trackStudio.dopeX({t})")
    box = studio.page.get_by_test_id("dopesheet").bounding_box()
    studio.page.mouse.click(x, box["y"] + 8)
    studio.settled()
    return studio.state()["time"]


def spaceball_motion(tx):
    """A Spaceball ``D`` packet pushing along x (``tx`` of 8000 is full deflection)."""
    import struct

    from trackcore_devices.spaceball_protocol import escape

    return b"D" + escape(struct.pack(">h6h", 16, tx, 0, 0, 0, 0, 0)) + b"\r"


def test_ik_posture_design_with_a_spaceball_through_track_devices(live, humanoid, bvh_dir):
    from devices_helpers import emulators
    from trackcore.bus import Subscriber

    studio, processes, config, folder = live
    page = studio.page
    while studio.state()["undo"]:  # back to the empty sequence the studio started with
        page.get_by_test_id("curves").press("Control+z")
        studio.settled()
    assert studio.state()["keys"] == {}
    (folder / "devices.toml").write_text(DEVICES)
    device = emulators.spaceball()
    try:
        runner = processes.start("run", "ik", "--rate", "50", "--param", "root=l_shoulder", "--param", "end=l_hand",
                                 "--json")
        assert json_line(runner, 30)["event"] == "ready"
        with Subscriber(["input/"], config) as inputs:
            daemon = processes.start("devices", "--config", folder / "devices.toml", "--serial",
                                     f"{device.port}:spaceball", "--no-hid")
            assert wait_until(lambda: any(m["kind"] == "added" for m in inputs.messages(0.2)), 15), daemon.errors
        wait_for_live_figure(studio, "ik")
        page.locator("#pick-ik-root").click()  # the root picked in the 3D view, the end in the hierarchy
        shoulder = page.evaluate("window.trackStudio.jointAt('r_shoulder')")
        page.mouse.click(shoulder["x"], shoulder["y"])
        page.locator("#pick-ik-end").click()
        page.locator('[data-node="r_hand"]').click()
        assert page.input_value("#ik-root") == "r_shoulder" and page.input_value("#ik-end") == "r_hand"
        page.locator("#ik-send").click()
        studio.settled()

        def drawn():  # the IK figure as the page last drew it: its right hand, its target (4x4), its frame number
            shown = page.evaluate("window.trackStudio.live('ik')")
            target = np.array(shown["targets"]["target"]).reshape(4, 4) if "target" in shown["targets"] else None
            return np.array(shown["positions"][shown["names"].index("r_hand")]), target, shown["n"]

        def hand():
            return drawn()[0]

        def target():
            return drawn()[1]

        assert wait_until(lambda: target() is not None and np.allclose(target()[:3, 3], hand(), atol=1e-9), 10), \
            "the new chain's target is not drawn on its end node"
        rest, rest_target = hand(), target()
        device.write(spaceball_motion(4000))  # half deflection along +x
        assert wait_until(lambda: hand()[0] - rest[0] > 0.08, 10), "the IK hand did not follow the Spaceball"
        following, moved, _ = drawn()  # the target drawn where the Spaceball took it: +x, unturned, ahead
        assert moved[0, 3] - rest_target[0, 3] > 0.08 and np.allclose(moved[1:3, 3], rest_target[1:3, 3], atol=1e-9)
        assert np.allclose(moved[:3, :3], rest_target[:3, :3], atol=1e-12) and moved[0, 3] >= following[0] - 1e-3
        device.write(spaceball_motion(0))
        last = {}

        def target_still():  # the same target in two frames drawn one after the other: the Spaceball let go
            _, now, n = drawn()
            before, last["seen"] = last.get("seen"), (n, now)
            return before is not None and before[0] != n and np.array_equal(before[1], now)

        assert wait_until(target_still, 10), "the IK target still moves after the Spaceball let go"
        studio.page.locator("#key-pose").click()
        studio.wait("window.trackStudio.state().undo[0] === 'key pose of ik' && window.trackStudio.state().idle")
        keyed = page.evaluate("window.trackStudio.tracks()")
        chain = [n for n in humanoid.dofs if n.startswith(("r_shoulder", "r_elbow", "r_wrist"))]
        assert set(chain) <= set(keyed) and not any(n.startswith("l_") for n in keyed)
        pose = np.array(humanoid.rest_pose, dtype=float)
        for name, track in keyed.items():
            pose[humanoid.dofs.index(name)] = track["v"][0]
        placed = kinematics.positions(humanoid, pose[None], ["r_hand"])[0, 0]
        still = kinematics.positions(humanoid, humanoid.rest_pose[None], ["r_hand"])[0, 0]
        assert placed[0] - still[0] > 0.08  # keyed where the Spaceball took the right hand
        record = page.get_by_test_id("record")  # Record keys the IK figure's every frame too
        record.click()
        studio.wait("Number((document.getElementById('record').textContent.match(/(\\d+) frames/) || [0, 0])[1]) >= 20",
                    20)
        record.click()
        studio.wait("window.trackStudio.state().undo[0].startsWith('record ik ') && window.trackStudio.state().idle")
        take = page.evaluate("window.trackStudio.tracks()")["r_elbow.flexion"]
        assert len(take["t"]) >= 20 and take["t"][0] == studio.state()["time"] and set(take["m"]) == {4}  # FREE

        page.locator("#ik-place").click()  # a target placed in the view: on the studio figure's right hip
        hip = page.evaluate("window.trackStudio.jointAt('r_hip')")
        page.mouse.click(hip["x"], hip["y"])
        goal = kinematics.positions(humanoid, pose[None], ["r_hip"])[0, 0]
        start = np.linalg.norm(hand() - goal)
        assert wait_until(lambda: np.linalg.norm(hand() - goal) < 0.5 * start, 10), "the IK did not go for the target"
        np.testing.assert_allclose(target()[:3, 3], goal, atol=1e-6)  # the target drawn where it was placed

        with listening(studio, ["input/trackball"], config) as listener:
            box = page.get_by_test_id("view3d").bounding_box()
            centre = (box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
            studio.drag(centre, (centre[0] + 80, centre[1] - 40), modifiers=("Control",))
            got = []
            assert receive_until(listener, got, lambda m: m.kind == "input", 10)
        assert all(m["device"] == "trackball" for m in got if m.kind == "input")

        write(folder / "cmu.trk", short_motion(bvh_dir, 30))  # Record into a figure of other DOFs: said, not done
        page.locator("body").press("Control+o")
        page.locator("#file-path").fill("cmu.trk")
        page.locator("#file-path").press("Enter")  # (the unsaved pose: the page asks, the test answers yes)
        studio.wait("window.trackStudio.state().file === 'cmu.trk' && window.trackStudio.state().idle")
        assert studio.dialogs[-1] == ("confirm", "Discard the unsaved changes?")
        page.get_by_test_id("record").click()
        studio.wait("/cannot record ik into studio/.test(document.getElementById('message').textContent)")
        assert "Hips" in page.inner_text("#message") and "pelvis.tx" in page.inner_text("#message")
        assert studio.state()["undo"] == [] and "Stop" not in page.inner_text("#record")
    finally:
        device.close()


def test_a_recorder_on_the_bus_records_the_edited_motion_the_play_head_plays(live, bvh_dir):
    """`track record` (a real process on the broker) follows the editor: its take of the studio's figure is the
    edited motion, sampled by the core at the times the page's play head published."""
    studio, processes, config, folder = live
    page = studio.page
    original = studio.sources["sparse"] = write(folder / "sparse.trk", sparse_motion(bvh_dir))
    path = studio.open_copy("sparse")  # (unsaved changes before: the page asks, the test answers yes)
    studio.search("leftleg.x")
    key = studio.key_at(KNEE, 1)
    assert key["x"] is not None and key["t"] < 1.5  # played past well before the end (2 s): the play head does not loop
    box = page.get_by_test_id("curves").bounding_box()
    towards = 60 if key["y"] < box["y"] + box["height"] / 2 else -60
    page.mouse.click(key["x"], key["y"])
    studio.drag((key["x"], key["y"]), (key["x"], key["y"] + towards))
    assert studio.state()["undo"] == ["move key"]
    page.locator("body").press("Control+s")
    studio.wait("!window.trackStudio.state().dirty")
    edited = formats.read(path)

    recorder = processes.start("record", "--out", folder / "takes", "--figure", "studio", "--json")
    assert json_line(recorder, 20)["event"] == "ready"
    with listening(studio, ["frame/studio", f"heartbeat/record-{recorder.pid}"], config) as bus:
        heard = []  # the recorder holds the studio's skeleton (the broker's retained copy): its path is open
        assert receive_until(bus, heard, lambda m: m.kind == "heartbeat" and m["node"] == f"record-{recorder.pid}"
                             and m["stats"]["skeletons"] == 1, 15), heard
        scrub_dope(studio, 0.0)
        page.get_by_test_id("curves").press(" ")
        assert receive_until(bus, heard, lambda m: m.kind == "frame" and m["t"] > key["t"] + 0.3, 15), \
            "the play head published no frames past the edited key"
        page.get_by_test_id("curves").press(" ")
        studio.wait("!window.trackStudio.state().playing")
        stopped_at = studio.state()["time"]
        assert receive_until(bus, heard, lambda m: m.kind == "frame" and m["t"] == stopped_at, 10)
    played = sorted({m["t"] for m in heard if m.kind == "frame"})
    assert processes.stop(recorder, 2) == 0  # SIGINT: the take is written
    events = []
    while not events or events[-1]["event"] != "stopped":
        events.append(json_line(recorder, 20))
    takes = [e for e in events if e["event"] == "take"]
    assert len(takes) == 1, events
    take = formats.read(takes[0]["paths"][0])
    times = take.sequence.times
    assert take.hierarchy.dofs == edited.hierarchy.dofs and len(times) >= 10
    assert set(played) <= set(times.tolist())  # every frame the play head published is in it
    recorded = dof_values(take.hierarchy, take.sequence, times)
    np.testing.assert_array_equal(recorded, dof_values(edited.hierarchy, edited.sequence, times))
    unedited = dof_values(edited.hierarchy, formats.read(original).sequence, times)
    knee = edited.hierarchy.dofs.index(KNEE)
    changed = np.flatnonzero(np.any(recorded != unedited, axis=0))
    assert changed.tolist() == [knee]  # the edit, and only the edit, is in the take
    assert np.abs(recorded[:, knee] - unedited[:, knee]).max() > np.radians(2)


def listening(studio, topics, config):
    """A Subscriber to ``topics`` whose subscriptions have reached the studio's publisher (it heard the studio's
    heartbeat, subscribed after them on the same socket)."""
    from urllib.parse import urlsplit

    from trackcore.bus import Subscriber

    node = f"studio-{urlsplit(studio.page.url).port}"
    subscriber = Subscriber([*topics, f"heartbeat/{node}"], config)
    heard = []
    assert receive_until(subscriber, heard, lambda m: m.kind == "heartbeat" and m["node"] == node, 10), heard
    return subscriber


def wait_until(predicate, timeout):
    from bus_helpers import wait_until as until

    return until(predicate, timeout, step=0.05)
