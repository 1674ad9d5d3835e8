"""glTF export and import: the round trip keeps positions, translations are the tracks' own Hermite keys,
rotations are unit, sign-continuous quaternions, foreign files and bad files are read or refused clearly."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from gltf_helpers import SHARED, height, needed, source_motion, world_positions
from motions import humanoid_walk
from trackcore import formats, kinematics
from trackcore.cli import main
from trackcore.edit import all_keys, assemble
from trackcore.errors import FormatError
from trackcore.formats.rig import rig_of
from trackcore.sequence import dof_values
from trackcore.track import SlopeMode
from trackcore.trim import trim

@pytest.fixture(scope="module")
def gltf_lib():
    return needed("pygltflib", "gltf")


def _accessor(gltf, index):
    accessor = gltf.accessors[index]
    view = gltf.bufferViews[accessor.bufferView]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}[accessor.type]
    data = gltf.binary_blob()[view.byteOffset + accessor.byteOffset:]
    return np.frombuffer(data, "<f4", count=accessor.count * width).reshape(accessor.count, width).astype(float)


@pytest.mark.parametrize("name", [n for n in SHARED if n != "zero_frames.bvh"] + ["humanoid"])
def test_bvh_to_gltf_to_bvh_keeps_every_joint_within_1e_6_of_the_height(gltf_lib, bvh_dir, tmp_path, name):
    motion = source_motion(bvh_dir, name)
    formats.write(tmp_path / "motion.glb", motion)
    back = formats.read(tmp_path / "motion.glb")
    assert back.hierarchy.dofs == motion.hierarchy.dofs and back.hierarchy.joint_names == motion.hierarchy.joint_names
    formats.write(tmp_path / "again.bvh", back)
    again = formats.read(tmp_path / "again.bvh")
    expected = world_positions(motion)
    tall = height(expected)
    for result in (back, again):
        assert np.abs(world_positions(result, motion.sequence.frame_times()) - expected).max() <= 1e-6 * tall


def test_a_skeleton_without_motion_stays_one(gltf_lib, bvh_dir, tmp_path):
    formats.write(tmp_path / "still.gltf", formats.read(bvh_dir / "zero_frames.bvh"))
    back = formats.read(tmp_path / "still.gltf")
    assert back.sequence.times.size == 0 and back.hierarchy.joint_names == ["Base", "End"]


def test_translations_are_cubic_splines_on_the_tracks_own_keys_and_slopes(gltf_lib, tmp_path):
    walk = humanoid_walk()
    cut = trim(walk.sequence, 0.213, 0.777)  # keys from the curve at the cuts, FREE slopes
    motion = type(walk)(walk.hierarchy, cut, meta=dict(walk.meta))
    formats.write(tmp_path / "walk.glb", motion)
    gltf = gltf_lib.GLTF2.load(str(tmp_path / "walk.glb"))
    pelvis = rig_of(walk.hierarchy).names.index("pelvis")
    animation = gltf.animations[0]
    [channel] = [c for c in animation.channels if c.target.node == pelvis and c.target.path == "translation"]
    sampler = animation.samplers[channel.sampler]
    assert sampler.interpolation == "CUBICSPLINE"
    times = _accessor(gltf, sampler.input)[:, 0]
    keys = _accessor(gltf, sampler.output).reshape(-1, 3, 3)
    for k, axis in enumerate("xyz"):
        track = cut.track(f"pelvis.t{axis}")
        assert np.allclose(times, track.times, atol=1e-6)
        offset = walk.hierarchy.node("pelvis").offset[k]
        assert np.allclose(keys[:, 1, k], track.values + offset, atol=1e-6)
        assert np.allclose(keys[:, 0, k], track.slopes, atol=1e-5)  # in tangents
        assert np.allclose(keys[:, 2, k], track.slopes, atol=1e-5)  # out tangents
    # every rotation: LINEAR, unit, never flipping to the other side between samples
    for channel in animation.channels:
        sampler = animation.samplers[channel.sampler]
        if channel.target.path == "rotation":
            assert sampler.interpolation == "LINEAR"
            quaternions = _accessor(gltf, sampler.output)
            assert np.allclose(np.linalg.norm(quaternions, axis=1), 1, atol=1e-6)
            assert np.all(np.einsum("fi,fi->f", quaternions[1:], quaternions[:-1]) >= 0)


def test_a_linear_segment_comes_back_linear_and_the_curve_exact(gltf_lib, tmp_path):
    from trackcore.edit import set_mode

    walk = humanoid_walk()
    key = float(walk.sequence.times[10])
    linear = set_mode(walk.sequence, key, "linear", dofs=["pelvis.tx", "pelvis.ty", "pelvis.tz"])
    motion = type(walk)(walk.hierarchy, linear, meta=dict(walk.meta))
    formats.write(tmp_path / "linear.gltf", motion)
    back = formats.read(tmp_path / "linear.gltf")
    probe = np.linspace(0, walk.sequence.end, 997)
    names = ["pelvis.tx", "pelvis.ty", "pelvis.tz"]
    assert np.abs(back.sequence.sample(probe, names) - linear.sample(probe, names)).max() < 1e-5
    assert back.sequence.track("pelvis.tx").modes[10] == SlopeMode.LINEAR


def test_inverse_bind_matrices_invert_the_rest_pose(gltf_lib, bvh_dir, tmp_path):
    motion = formats.read(bvh_dir / "walk01_zxy.bvh")
    formats.write(tmp_path / "walk.glb", motion)
    gltf = gltf_lib.GLTF2.load(str(tmp_path / "walk.glb"))
    inverse = _accessor(gltf, gltf.skins[0].inverseBindMatrices).reshape(-1, 4, 4).transpose(0, 2, 1)
    world = {}
    for k, node in enumerate(gltf.nodes):
        local = np.eye(4)
        local[:3, 3] = node.translation or [0, 0, 0]
        local[:3, :3] = Rotation.from_quat(node.rotation or [0, 0, 0, 1]).as_matrix()
        world[k] = local
    for k, node in enumerate(gltf.nodes):  # parents come first
        for child in node.children:
            world[child] = world[k] @ world[child]
    for k, joint in enumerate(gltf.skins[0].joints):
        assert np.allclose(inverse[k] @ world[joint], np.eye(4), atol=1e-4)


def _foreign_file(lib, path, nodes, animations):
    """Write a hand-made .glb: ``animations`` is a list of [(node, path, interpolation, times, values)]."""
    blob, views, accessors = bytearray(), [], []

    def add(array, kind):
        array = np.asarray(array, np.float32)
        views.append(lib.BufferView(buffer=0, byteOffset=len(blob), byteLength=array.nbytes))
        blob.extend(array.tobytes())
        bounds = {"min": [float(array.min())], "max": [float(array.max())]} if kind == "SCALAR" else {}
        accessors.append(lib.Accessor(bufferView=len(views) - 1, componentType=5126, count=len(array), type=kind,
                                      **bounds))
        return len(accessors) - 1

    built = []
    for channels in animations:
        samplers, targets = [], []
        for node, target, interpolation, times, values in channels:
            samplers.append(lib.AnimationSampler(input=add(times, "SCALAR"), output=add(values, f"VEC{len(values[0])}"),
                                                 interpolation=interpolation))
            targets.append(lib.AnimationChannel(sampler=len(samplers) - 1,
                                                target=lib.AnimationChannelTarget(node=node, path=target)))
        built.append(lib.Animation(name=f"clip{len(built)}", samplers=samplers, channels=targets))
    gltf = lib.GLTF2(scene=0, scenes=[lib.Scene(nodes=[0])], nodes=nodes, buffers=[lib.Buffer(byteLength=len(blob))],
                     bufferViews=views, accessors=accessors, animations=built)
    gltf.set_binary_blob(bytes(blob))
    path.write_bytes(b"".join(gltf.save_to_bytes()))
    return path


def _arm(lib):
    """A scaled root with a rest rotation, an arm and a hand."""
    return [lib.Node(name="root", children=[1], scale=[2, 2, 2],
                     rotation=Rotation.from_euler("z", 90, degrees=True).as_quat().tolist()),
            lib.Node(name="arm", children=[2], translation=[0, 1, 0]),
            lib.Node(name="hand", translation=[0, 0, 1])]


def test_a_foreign_file_becomes_one_joint_per_node(gltf_lib, tmp_path):
    """A hand-made file: a scaled root with a rest rotation, a LINEAR and a STEP channel."""
    times = np.array([0.0, 0.5, 1.0])
    moves = np.array([[0, 0, 0], [1, 0, 0], [1, 2, 0]])
    turns = Rotation.from_euler("y", [[0], [45], [90]], degrees=True).as_quat()
    path = _foreign_file(gltf_lib, tmp_path / "foreign.glb", _arm(gltf_lib),
                         [[(1, "translation", "LINEAR", times, moves), (1, "rotation", "STEP", times, turns)]])
    motion = formats.read(path)
    assert motion.hierarchy.joint_names == ["root", "arm", "hand"]
    root = Rotation.from_euler("z", 90, degrees=True)
    expected = []
    for t in (0.0, 0.25, 0.5, 0.75, 1.0):
        move = np.interp(t, times, moves[:, 0]), np.interp(t, times, moves[:, 1]), 0.0
        turn = Rotation.from_euler("y", [0, 45, 90][min(int(t / 0.5), 2)], degrees=True)
        arm = root.apply(np.array(move) * 2)
        hand = arm + root.apply(turn.apply([0, 0, 1]) * 2)
        expected.append([np.zeros(3), arm, hand])
    got = world_positions(motion, np.array([0.0, 0.25, 0.5, 0.75, 1.0]))
    assert np.abs(got - np.array(expected)).max() < 1e-6
    formats.write(tmp_path / "foreign.bvh", motion)  # BVH-like channel names: BVH export works
    bvh = formats.read(tmp_path / "foreign.bvh")  # the channel-less leaf comes back as a site
    h = bvh.hierarchy
    at = np.array([0.0, 0.5, 1.0])
    nodes = [h.group(n).frame if n in h.joint_names else h.index(n) for n in ("root", "arm", "hand")]
    got = kinematics.positions(h, dof_values(h, bvh.sequence, at), nodes=nodes)
    assert np.abs(got - np.array(expected)[[0, 2, 4]]).max() < 1e-5


def test_every_animation_of_a_foreign_file_is_a_take_and_a_node_another_take_moves_holds_its_rest(gltf_lib, tmp_path):
    times = np.array([0.0, 1.0])
    path = _foreign_file(gltf_lib, tmp_path / "clips.glb", _arm(gltf_lib), [
        [(1, "translation", "LINEAR", times, [[0, 1, 0], [3, 1, 0]])],
        [(2, "rotation", "LINEAR", times, Rotation.from_euler("x", [[0], [90]], degrees=True).as_quat())]])
    motion = formats.read(path)
    takes = (motion.sequence, *motion.extra_sequences)
    assert [take.meta.get("name") for take in takes] == ["clip0", "clip1"]
    root = Rotation.from_euler("z", 90, degrees=True)
    h = motion.hierarchy
    hand = h.group("hand").frame
    slide, bend = (kinematics.positions(h, dof_values(h, take, [1.0]), nodes=[hand])[0, 0] for take in takes)
    assert np.allclose(slide, root.apply([3, 1, 1]) * 2, atol=1e-6)  # the arm slid, the hand is straight
    assert np.allclose(bend, root.apply([0, 1, 1]) * 2, atol=1e-6)  # the arm at rest (the hand turns in place)
    assert np.allclose(kinematics.forward(h, dof_values(h, takes[1], [1.0]))[0, hand, :3, :3],
                       (root * Rotation.from_euler("x", 90, degrees=True)).as_matrix(), atol=1e-6)


def test_every_take_goes_out_and_comes_back_with_its_name_and_span(gltf_lib, tmp_path, capsys):
    walk = humanoid_walk()
    short = trim(walk.sequence, 0.2, 0.6).replace(meta={"name": "step"})
    still = trim(walk.sequence, 0.0, 0.4)
    still = still.replace(channels={n: c for n, c in still.channels.items() if not n.startswith("pelvis.t")})
    still = assemble(None, {n: type(k)(k.times[[0, -1]], np.zeros(2), np.zeros(2), np.full(2, SlopeMode.FREE, np.int8),
                                       0.0) for n, k in all_keys(still).items()})
    motion = walk.replace(extra_sequences=(short, still.replace(rate=walk.sequence.rate)))
    formats.write(tmp_path / "takes.trk", motion)
    assert main(["convert", str(tmp_path / "takes.trk"), str(tmp_path / "takes.glb")]) == 0
    back = formats.read(tmp_path / "takes.glb")
    names = [take.meta.get("name") for take in (back.sequence, *back.extra_sequences)]
    assert names == [walk.hierarchy.name, "step", f"{walk.hierarchy.name}_3"]
    capsys.readouterr()
    assert main(["info", str(tmp_path / "takes.glb"), "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)["takes"]
    assert [(t["name"], t["start_s"], t["frames"]) for t in listed] == [(names[0], 0.0, 51), ("step", 0.2, 21),
                                                                       (names[2], 0.0, 21)]
    assert main(["info", str(tmp_path / "takes.glb")]) == 0
    assert "3 takes: humanoid (0..1 s), step (0.2..0.6 s)" in capsys.readouterr().out
    for ours, theirs in zip((walk.sequence, short, still), (back.sequence, *back.extra_sequences)):
        assert (theirs.start, theirs.end) == pytest.approx((ours.start, ours.end), abs=1e-9)
        times = ours.frame_times()
        expected = world_positions(motion.replace(sequence=ours), times)
        assert np.abs(world_positions(back.replace(sequence=theirs), times) - expected).max() <= 1e-6 * height(expected)


@pytest.mark.parametrize("content, message", [
    (b"glTF\x02\x00\x00\x00", "not a readable glTF"),
    (b"{not json", "not a readable glTF"),
    (json.dumps({"asset": {"version": "2.0"}, "buffers": [{"uri": "../../etc/passwd", "byteLength": 4}]}).encode(),
     "not a plain file name"),
    (json.dumps({"asset": {"version": "2.0"}, "nodes": [{"name": "a"}],
                 "buffers": [{"uri": "data:application/octet-stream;base64,AAAA", "byteLength": 3}],
                 "bufferViews": [{"buffer": 0, "byteLength": 3}],
                 "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "SCALAR"}],
                 "animations": [{"samplers": [{"input": 0, "output": 0}],
                                 "channels": [{"sampler": 0, "target": {"node": 0, "path": "rotation"}}]}]}).encode(),
     "reaches past its buffer view"),
])
def test_bad_files_are_refused_naming_the_file(gltf_lib, tmp_path, capsys, content, message):
    path = tmp_path / ("bad.glb" if content.startswith(b"glTF") else "bad.gltf")
    path.write_bytes(content)
    with pytest.raises(FormatError, match=message) as caught:
        formats.read(path)
    assert str(path) in str(caught.value)
    assert main(["info", str(path)]) == 2
    assert capsys.readouterr().err.startswith("track: error:")


def test_every_verb_reads_gltf_and_a_mesh_needs_gltf_or_usd_output(gltf_lib, bvh_dir, tmp_path, capsys):
    out = tmp_path / "walk.glb"
    assert main(["convert", str(bvh_dir / "walk01_zxy.bvh"), str(out), "--mesh", "capsule"]) == 0
    capsys.readouterr()
    assert main(["positions", str(out), "--frames", "0:2", "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["positions"]) == 2
    assert main(["convert", str(bvh_dir / "walk01_zxy.bvh"), str(tmp_path / "x.bvh"), "--mesh", "capsule"]) == 2
    assert "--mesh goes with glTF" in capsys.readouterr().err


@pytest.mark.parametrize("key, value", [("rate", 1e308), ("first", 1e308), ("shift", -1e300), ("frame_time", -1.0),
                                        ("rate", "fast")])
def test_an_absurd_time_base_in_our_extras_is_refused_in_one_line(gltf_lib, bvh_dir, tmp_path, capsys, key, value):
    """Found by fuzzing: a rate of 1e308 was a traceback from numpy, a first instant of 1e308 overflow warnings."""
    path = tmp_path / "odd.gltf"
    formats.write(path, formats.read(bvh_dir / "simple_2joint.bvh"))
    content = json.loads(path.read_text())
    content["animations"][0]["extras"]["trackcore"][key] = value
    path.write_text(json.dumps(content))
    assert main(["info", str(path)]) == 2
    error = capsys.readouterr().err
    assert error.startswith(f"track: error: {path}: animation 0: extras.trackcore.{key} must be a number")
    assert len(error.strip().splitlines()) == 1


def test_blenders_scale_noise_is_uniform_its_constant_scales_ignored_a_real_one_refused(gltf_lib, tmp_path, capsys):
    nodes = _arm(gltf_lib)
    nodes[1].scale = [1.0, 0.99999994, 1.0000243]  # as Blender writes a bone's rest scale
    times = np.arange(25) / 24.0 + 1 / 24  # float32 times: a median step of 1 / 23.999997 s
    still = [(1, "scale", "LINEAR", times, np.tile(nodes[1].scale, (25, 1)))]
    turns = [(1, "rotation", "LINEAR", times, Rotation.from_euler("y", times[:, None] * 90, degrees=True).as_quat())]
    motion = formats.read(_foreign_file(gltf_lib, tmp_path / "blender.glb", nodes, [turns + still]))
    assert motion.sequence.rate == 24.0 and motion.sequence.frame_times().size == 25
    growing = [(1, "scale", "LINEAR", times, np.outer(1 + times, [1, 1, 1]))]
    path = _foreign_file(gltf_lib, tmp_path / "growing.glb", _arm(gltf_lib), [turns + growing])
    assert main(["info", str(path)]) == 2
    assert "node 1 (arm) is scaled over time, which moves its children" in capsys.readouterr().err
