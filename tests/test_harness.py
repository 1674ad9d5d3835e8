"""The hardening harness: every reader and every verb tried with bad input (hypothesis).

Readers (BVH, .trk, glTF and GLB, CSV, journal, OBJ, TOML/JSON configs) get mutated copies of valid files and must
return or raise a TrackError, nothing else. Verbs run in this process (``cli.main``) with mutated
inputs and bad arguments and must keep the rules of ``harness.check``: one error line or success,
no traceback, no input changed, no NaN in JSON. The daemons run as processes (tests/test_harness_daemons.py).
HARNESS_EXAMPLES=N runs N examples per test instead of the suite's few.
"""

import json
import os
import shutil
from pathlib import Path

import msgpack
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from harness import BAD_NUMBERS, FLAT, Snapshot, check, fresh_dir, msgpack_mutations, run, text_mutations
from trackcore import formats
from trackcore.errors import TrackError
from trackcore.figure import humanoid
from trackcore.formats import bvh, native
from trackcore.sequence import Motion, Sequence

EXAMPLES = int(os.environ.get("HARNESS_EXAMPLES", "12"))
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, derandomize="HARNESS_EXAMPLES" not in os.environ,
                    suppress_health_check=list(HealthCheck), database=None)

PARAMS = b'rv = 1.2\nstep_length = 1.0\n'
JOINT_MAP = b'[joints]\nEnd = "End"\n'
PAIRS = b'[pairs]\nBase = "End"\n'
OBJ = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1/1 2/2 4/4\n"
SETUP = b'[supervisor]\nbackoff = 1.0\n\n[[node]]\nname = "bus"\nverb = "bus"\nrestart = "always"\n'
BUS = b'[endpoints]\npub = "tcp://127.0.0.1:7410"\n'


def _journal(motion):
    h = motion.hierarchy
    skeleton = {"figure": "simple", "dofs": list(h.dofs), "layout": h.layout(), "hierarchy": h.to_dict(),
                "rate": motion.sequence.rate}
    times, values = motion.sequence.frames(h.dofs)
    records = [{"journal": "trackcore", "version": 1, "skeleton": skeleton}]
    records += [{"n": k, "t": float(t), "values": np.asarray(v, "<f8").tobytes(), "lost": 0}
                for k, (t, v) in enumerate(zip(times, values))]
    return b"".join(msgpack.packb(r, use_bin_type=True, default=formats.plain) for r in records)


@pytest.fixture(scope="module")
def valid(tmp_path_factory, bvh_dir):
    """A folder of valid inputs of every kind the verbs read."""
    root = tmp_path_factory.mktemp("valid")
    simple = bvh.read(bvh_dir / "simple_2joint.bvh")
    shutil.copy(bvh_dir / "simple_2joint.bvh", root / "a.bvh")
    native.write(root / "a.trk", simple)
    figure = humanoid()
    times = np.arange(6) / 20
    walk = Motion(figure, Sequence.from_frames(times, figure.dofs, np.zeros((6, len(figure.dofs))), rate=20),
                  meta={"frame_time": 0.05})
    bvh.write(root / "h.bvh", walk)
    formats.write(root / "a.gltf", simple)  # JSON with the buffer as a data URI
    formats.write(root / "a.glb", simple)
    files = {"a.csv": b"time,x\n0,1\n", "take.journal": _journal(simple), "mesh.obj": OBJ,
             "params.toml": PARAMS, "map.toml": JOINT_MAP, "pairs.toml": PAIRS, "setup.toml": SETUP,
             "bus.toml": BUS}
    for name, data in files.items():
        (root / name).write_bytes(data)
    return root


# -- readers --------------------------------------------------------------------------------------

def _readers():
    from trackcore.bus import config as bus_config
    from trackcore.mirror import read_map
    from trackcore.nodes import obj, supervisor
    from trackcore.params import read_values
    from trackcore.same_figure import read_joint_map

    return {
        "a.bvh": formats.read, "h.bvh": formats.read, "a.trk": formats.read, "a.csv": formats.read,
        "a.gltf": formats.read, "a.glb": formats.read,
        "take.journal": _recovered, "mesh.obj": obj.read,
        "params.toml": read_values, "map.toml": read_joint_map, "pairs.toml": read_map,
        "setup.toml": lambda p: supervisor.load(p, {"bus", "record", "play"}),
        "bus.toml": lambda p: bus_config.load(None, None, p),
    }


def _recovered(path):
    """A journal as `track recover` reads it (the recorder's own reader, journal.read, lets damage through
    to the verb, which turns it into one error line)."""
    check(run(["recover", path, path.with_suffix(".trk")]))


def _mutations(name, data):
    if name.endswith(".trk"):
        return msgpack_mutations(data)
    if name.endswith(".journal"):
        return msgpack_mutations(data, records=True)
    return text_mutations(data)


@pytest.mark.parametrize("name", sorted(_readers()))
def test_every_reader_reads_or_raises_a_track_error(valid, tmp_path_factory, name):
    reader = _readers()[name]
    folder = tmp_path_factory.mktemp("reader")
    suffix = Path(name).suffix

    @SETTINGS
    @given(_mutations(name, (valid / name).read_bytes()))
    def attempt(data):
        path = folder / f"input{suffix}"
        path.write_bytes(data)
        try:
            reader(path)
        except TrackError:
            pass

    attempt()


# -- verbs ----------------------------------------------------------------------------------------

def numbers(*good):
    return st.sampled_from([*good, *BAD_NUMBERS])


class Inputs:
    """Draws input paths for one example: a valid file, a mutated copy, or a path that is no file."""

    def __init__(self, valid, folder, draw):
        self.valid, self.folder, self.draw = valid, folder, draw
        self.count = 0

    def __call__(self, name):
        choice = self.draw(st.sampled_from(["valid", "valid", "mutated", "mutated", "missing", "folder"]))
        if choice == "missing":
            return str(self.folder / f"missing-{name}")
        if choice == "folder":
            return str(self.valid)
        if choice == "valid":
            return str(self.valid / name)
        self.count += 1
        path = self.folder / f"in{self.count}-{name}"
        path.write_bytes(self.draw(_mutations(name, (self.valid / name).read_bytes())))
        return str(path)


def _motion(inputs):
    return inputs(inputs.draw(st.sampled_from(["a.bvh", "a.trk", "h.bvh", "a.glb"])))


def _output(inputs, source, *extensions):
    """An output path: a new file of some extension, the input ``source`` (refused), a folder, or a bad place."""
    choice = inputs.draw(st.sampled_from(["new", "new", "new", "input", "folder", "nowhere"]))
    if choice == "input":
        return source
    if choice == "folder":
        return str(inputs.folder)
    if choice == "nowhere":
        return "/proc/no/such/place" + inputs.draw(st.sampled_from(extensions))
    return str(inputs.folder / f"out{inputs.draw(st.sampled_from(extensions))}")


def _some(inputs, *options):
    """A few of ``options`` (pairs of flag and value strategy, or a lone flag), drawn in order."""
    argv = []
    for option in options:
        if inputs.draw(st.booleans()):
            flag, values = option if isinstance(option, tuple) else (option, None)
            argv += [flag] if values is None else [flag, inputs.draw(values)]
    return argv


MOTION_OUT = (".trk", ".bvh", ".csv", ".txt", "")
TIMES = numbers("0", "0.0333333", "0.02", "0.5")


def _info(i):
    return ["info", _motion(i), *_some(i, "--json", "--keys", ("--scale", numbers("2.54")))]


def _positions(i):
    return ["positions", _motion(i), *_some(i, ("--frames", st.sampled_from(["0:1", "1", "-1", "5", "a:b", ":"])),
                                            ("--rate", numbers("60")), "--json", ("--scale", numbers("0.5")))]


def _convert(i):
    source = _motion(i)
    return ["convert", source, _output(i, source, *MOTION_OUT),
            *_some(i, ("--rate", numbers("24")), ("--precision", numbers("3", "17", "18")), "--json")]


def _edit(i):
    what = i.draw(st.sampled_from([["--value", i.draw(numbers("10"))], ["--slope", i.draw(numbers("1"))],
                                   ["--mode", i.draw(st.sampled_from(["flat", "stepped", "bogus"]))],
                                   ["--insert"], ["--remove"]]))
    source = _motion(i)
    return ["edit", source, _output(i, source, *MOTION_OUT), "--at", i.draw(TIMES), *what,
            *_some(i, ("--dofs", st.sampled_from(["End.Xrotation", "nosuch", ",", "l_knee.flexion"])),
                   ("--insert-value", numbers("3")), "--json")]


def _retime(i):
    source = _motion(i)
    return ["retime", source, _output(i, source, *MOTION_OUT),
            "--mode", i.draw(st.sampled_from(["single", "shift", "squeeze-stretch", "bogus"])),
            "--at", i.draw(TIMES), "--to", i.draw(TIMES),
            *_some(i, ("--left", TIMES), ("--right", TIMES), ("--side", st.sampled_from(["before", "after"])),
                   "--json")]


def _compress(i):
    source = _motion(i)
    return ["compress", source, _output(i, source, *MOTION_OUT),
            *_some(i, ("--tolerance", st.sampled_from(["1%", "0.5", "-1", "0%", "nan%", "abc", "1e9"])),
                   ("--metric", st.sampled_from(["position", "max", "area"])),
                   ("--method", st.sampled_from(["refit", "track1994"])), "--json")]


def _concat(i):
    source = _motion(i)
    return ["concat", _motion(i), source, _output(i, source, *MOTION_OUT),
            *_some(i, ("--mode", st.sampled_from(["absolute", "relative"])), ("--delay", numbers("0.1")),
                   ("--repeat", st.sampled_from(["1", "-1", "17", "x"])), ("--map", st.just(i("map.toml"))),
                   ("--dofs", st.sampled_from(["Base.Xposition", "nosuch"])), "--json")]


def _blend(i):
    source = _motion(i)
    return ["blend", source, _motion(i), _output(i, source, *MOTION_OUT),
            "--overlap", i.draw(st.sampled_from(["0:0.02", "0.01:0.03", "1:0", "x", "0:nan", "0:inf", "5:6"])),
            *_some(i, ("--tolerance", numbers("0.1")), ("--mode", st.sampled_from(["absolute", "relative"])),
                   "--no-euler-filter", ("--map", st.just(i("map.toml"))), "--json")]


def _plot(i):
    source = _motion(i)
    return ["plot", source, "--out", _output(i, source, ".png", ".bvh"),
            *_some(i, ("--compare", st.just(_motion(i))), ("--dofs", st.sampled_from(["End.Xrotation", "nosuch"])),
                   "--slopes", ("--width", numbers("200")), ("--height", numbers("200")), "--json")]


def _walk(i):
    params = i("params.toml")
    return ["walk", _output(i, params, *MOTION_OUT), "--duration", i.draw(numbers("0.2")),
            *_some(i, ("--rv", numbers("1.5")), ("--rate", numbers("20")), ("--height", numbers("1.6")),
                   ("--path", st.sampled_from(["circle:3", "circle:0", "1,2;3,4", "x", "circle:nan"])),
                   ("--param", st.sampled_from(["step_length=1.1", "nosuch=1", "rv=nan", "="])),
                   ("--params", st.just(params)), "--json")]


def _sample(i):
    params = i("params.toml")
    return ["sample", i.draw(st.sampled_from(["walking", "keyframe", "nosuch", "../x"])),
            _output(i, params, *MOTION_OUT),
            "--duration", i.draw(numbers("0.2")),
            *_some(i, ("--rate", numbers("20")), ("--param", st.sampled_from(["rv=1", "keys=", "x"])),
                   ("--params", st.just(params)), "--json")]


def _trim(i):
    source = _motion(i)
    return ["trim", source, _output(i, source, *MOTION_OUT),
            *_some(i, ("--from", TIMES), ("--to", TIMES), ("--frames", st.sampled_from(["0:1", "x", "5:2"])),
                   "--rebase", "--json")]


def _diff(i):
    return ["diff", _motion(i), _motion(i),
            *_some(i, ("--tolerance", st.sampled_from(["1%", "0.1", "-1", "x"])), ("--rate", numbers("30")),
                   ("--top", st.sampled_from(["1", "-1", "x"])), "--json")]


def _mirror(i):
    source = _motion(i)
    return ["mirror", source, _output(i, source, *MOTION_OUT),
            *_some(i, ("--axis", st.sampled_from(["x", "y", "z"])), ("--map", st.just(i("pairs.toml"))), "--json")]


def _correct(i):
    source = _motion(i)
    return ["correct", source, _output(i, source, *MOTION_OUT),
            "--effectors", i.draw(st.sampled_from(["End", "End.end", "l_heel,r_heel", "nosuch", ","])),
            *_some(i, ("--floor", numbers("-1")), ("--plane", st.sampled_from(["0,0,0,0,1,0", "0,0,0,0,0,0", "1,2"])),
                   ("--sphere", st.sampled_from(["0,0,0,1", "0,0,0,-1:inside", "0,0,0,nan"])),
                   ("--thickness", numbers("0.01")), ("--rate", numbers("20")), ("--max-step", numbers("0.2")),
                   "--json")]


def _recover(i):
    journal = i("take.journal")
    return ["recover", journal, _output(i, journal, *MOTION_OUT), *_some(i, "--json")]


def _render(i):
    return ["render", _motion(i), "--out", _output(i, str(i.valid / "a.bvh"), ".png", ".gif", ".jpg"),
            *_some(i, ("--frames", st.sampled_from(["0:1", "1", "x", "5:2"])),
                   ("--size", st.sampled_from(["64x48", "0x0", "x", "99999x99999", "-1x5"])),
                   ("--camera", st.sampled_from(["side", "front", "orbit"])), ("--fps", numbers("5")),
                   ("--mesh", st.just(i("mesh.obj"))), "--json")]


def _keys(i):
    return ["keys", i.draw(st.sampled_from([str(i.folder / "keys"), str(i.valid / "a.bvh"), "/proc/nope"])),
            *_some(i, ("--name", st.sampled_from(["server", "../up", "", "a/b", "."])), "--json")]


VERBS = {"info": _info, "positions": _positions, "convert": _convert, "edit": _edit, "retime": _retime,
         "compress": _compress, "concat": _concat, "blend": _blend, "plot": _plot, "walk": _walk, "sample": _sample,
         "trim": _trim, "diff": _diff, "mirror": _mirror, "correct": _correct, "recover": _recover, "keys": _keys,
         "render": _render}
STATUS = {"diff": (0, 1)}  # diff: 1 when the motions differ


def _allowed(verb, argv):
    """The statuses besides 2 a run may end with: compress of a folder is 1 when a file of it failed."""
    return (0, 1) if verb == "compress" and Path(argv[1]).is_dir() else STATUS.get(verb, (0,))


@pytest.mark.parametrize("verb", sorted(VERBS))
def test_every_verb_answers_bad_input_with_one_error_line_and_changes_no_input(valid, tmp_path_factory, verb):
    build = VERBS[verb]
    root = tmp_path_factory.mktemp(verb)
    before = Snapshot(valid)

    @SETTINGS
    @given(st.data())
    def attempt(data):
        folder = fresh_dir(root, "example")
        argv = build(Inputs(valid, folder, data.draw))
        mutated = Snapshot(*[a for a in argv if a.startswith(str(folder)) and Path(a).is_file()])
        outcome = run(argv)
        check(outcome, _allowed(verb, argv))
        before.assert_unchanged(outcome)
        mutated.assert_unchanged(outcome)

    attempt()


def test_every_verb_works_on_a_flat_figure_with_a_joint_without_channels(tmp_path, monkeypatch):
    """The figure of harness.FLAT through every verb on files: each succeeds, and the input keeps its bytes."""
    monkeypatch.chdir(tmp_path)
    Path("flat.bvh").write_text(FLAT)
    before = Snapshot("flat.bvh")
    runs = [["info", "flat.bvh", "--json"], ["positions", "flat.bvh", "--sites", "--json"],
            ["compress", "flat.bvh", "c.trk"], ["compress", "flat.bvh", "m.trk", "--metric", "max"],
            ["edit", "flat.bvh", "e.bvh", "--at", "0.1", "--value", "3"],
            ["retime", "flat.bvh", "r.bvh", "--mode", "squeeze-stretch", "--at", "0.1", "--to", "0.15",
             "--left", "0", "--right", "0.3"],
            ["concat", "flat.bvh", "flat.bvh", "cc.bvh"],
            ["blend", "flat.bvh", "flat.bvh", "b.trk", "--overlap", "0.1:0.2"],
            ["plot", "flat.bvh", "--out", "p.png"], ["trim", "flat.bvh", "t.bvh", "--from", "0.1"],
            ["diff", "flat.bvh", "cc.bvh"], ["mirror", "flat.bvh", "m.bvh"],
            ["correct", "flat.bvh", "f.trk", "--floor", "0", "--effectors", "Foot"],
            ["render", "flat.bvh", "--out", "r.png"], *[["convert", "flat.bvh", f"o{suffix}"] for suffix in
                                                        (".trk", ".bvh", ".csv", ".glb", ".usda")]]
    for argv in runs:
        outcome = run([*argv, "--json"] if "--json" not in argv else argv)
        check(outcome, (0, 1) if argv[0] == "diff" else (0,))
        assert outcome.code in (0, 1), outcome
    before.assert_unchanged()
    again, first = (json.loads(run(["info", name, "--json"]).out) for name in ("o.bvh", "flat.bvh"))
    assert {**again, "input": None, "figure": None} == {**first, "input": None, "figure": None}  # Leg kept


def test_demo_refuses_bad_places_and_numbers_in_one_line(tmp_path):
    (tmp_path / "a-file").write_text("not a folder")
    for argv in (["--out", str(tmp_path / "a-file")], ["--out", "/proc/no/such"], ["--speed", "nan"],
                 ["--duration", "inf"], ["--rate", "1e9"], ["--rate", "-1"]):
        outcome = run(["demo", *argv])
        check(outcome)
        assert outcome.code == 2, outcome
    assert (tmp_path / "a-file").read_text() == "not a folder"


def test_plugins_json_is_plain():
    outcome = run(["plugins", "--json"])
    check(outcome)
    assert outcome.code == 0 and outcome.out.strip(), outcome
