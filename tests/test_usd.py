"""USD export as UsdSkel: read back with pxr, the joint world transforms UsdSkel computes equal ours within
1e-6 of the body height at every frame; a skinned mesh deforms as `track deform` deforms it."""

import numpy as np
import pytest

from gltf_helpers import SHARED, height, needed, source_motion, world_positions
from trackcore import formats
from trackcore.cli import main
from trackcore.errors import FormatError
from trackcore.kinematics import forward
from trackcore.nodes import skin
from trackcore.sequence import dof_values


@pytest.fixture(scope="module")
def pxr():
    return needed("pxr", "usd")


def skeleton_query(path):
    from pxr import Usd, UsdSkel

    stage = Usd.Stage.Open(str(path))
    root = UsdSkel.Root(stage.GetDefaultPrim())
    cache = UsdSkel.Cache()
    cache.Populate(root, Usd.TraverseInstanceProxies())
    skeleton = UsdSkel.Skeleton(stage.GetDefaultPrim().GetChild("Skeleton"))
    return stage, cache, cache.GetSkelQuery(skeleton)


@pytest.mark.parametrize("name, suffix", [(n, ".usdc") for n in SHARED if n != "zero_frames.bvh"]
                         + [("humanoid", ".usdc"), ("humanoid", ".usda"), ("walk01_zxy.bvh", ".usda")])
def test_usdskel_joint_world_transforms_equal_ours(pxr, bvh_dir, tmp_path, name, suffix):
    from pxr import Usd, UsdGeom

    motion = source_motion(bvh_dir, name)
    path = tmp_path / f"motion{suffix}"
    formats.write(path, motion)
    stage, _, query = skeleton_query(path)
    names = list(query.GetSkeleton().GetPrim().GetCustomDataByKey("trackcore:jointNames"))
    columns = [names.index(joint) for joint in motion.hierarchy.joint_names]
    frames = [motion.hierarchy.group(joint).frame for joint in motion.hierarchy.joint_names]
    ours = world_positions(motion)
    h = motion.hierarchy
    rotations = forward(h, dof_values(h, motion.sequence, motion.sequence.frame_times()))[:, frames, :3, :3]
    rate = stage.GetTimeCodesPerSecond()
    worst = 0.0
    for k, t in enumerate(motion.sequence.frame_times()):
        world = np.array(query.ComputeJointWorldTransforms(UsdGeom.XformCache(Usd.TimeCode(t * rate))))
        worst = max(worst, np.abs(world[columns, 3, :3] - ours[k]).max())
        assert np.allclose(np.swapaxes(world[columns, :3, :3], 1, 2), rotations[k], atol=1e-5)
    assert worst <= 1e-6 * height(ours)


def test_a_skinned_mesh_deforms_as_track_deform_does(pxr, tmp_path):
    from pxr import Usd, UsdGeom, UsdSkel

    motion = source_motion(None, "humanoid")
    h = motion.hierarchy
    bound = skin.bind(h, *skin.capsules(h))
    path = tmp_path / "walk.usdc"
    formats.write(path, motion, skin=bound)
    stage, cache, query = skeleton_query(path)
    mesh = stage.GetDefaultPrim().GetChild("Mesh")
    skinning = cache.GetSkinningQuery(mesh)
    rest_points = UsdGeom.Mesh(mesh).GetPointsAttr().Get()
    rate = stage.GetTimeCodesPerSecond()
    for t in motion.sequence.frame_times()[::10]:
        code = Usd.TimeCode(t * rate)
        transforms = query.ComputeSkinningTransforms(code)
        points = rest_points.__class__(rest_points)
        assert skinning.ComputeSkinnedPoints(transforms, points, code)
        ours = bound.deform(dof_values(h, motion.sequence, [t])[0])
        assert np.abs(np.array(points) - ours).max() <= 1e-5 * h.meta["height"]
    assert UsdSkel.BindingAPI(mesh).GetJointIndicesPrimvar().GetElementSize() == 4


def test_usd_is_written_only_and_errors_are_one_line(pxr, bvh_dir, tmp_path, capsys):
    out = tmp_path / "walk.usda"
    assert main(["convert", str(bvh_dir / "walk01_zxy.bvh"), str(out), "--mesh", "capsule"]) == 0
    assert out.read_text().startswith("#usda 1.0")
    with pytest.raises(FormatError, match="can be written, not read"):
        formats.read(out)
    assert main(["convert", str(bvh_dir / "walk01_zxy.bvh"), str(tmp_path / "no" / "such" / "dir.usdc")]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("track: error:")
