"""USD export (.usda text, .usdc or .usd crate) as UsdSkel, through Pixar's usd-core (pxr).

A SkelRoot holds a Skeleton whose joints are the rig joints (:mod:`trackcore.formats.rig`:
joints and end sites, as paths from the root, each name made a valid identifier), with
their rest transforms (local) and bind transforms (world) of the rest pose; and a
SkelAnimation, its animation source, with translations, rotations and scales at every
frame (time codes are frames: ``timeCodesPerSecond`` is the rate). An optional bound
skin becomes a skinned Mesh (four joint indices and weights per vertex). The stage is Y
up, or Z up for a figure turned so (:mod:`trackcore.reorient`), in metres when the figure
says so (``metersPerUnit``). The
joints' own names are kept in the Skeleton's ``customData`` (``trackcore:jointNames``).
"""

import re
from pathlib import Path

import numpy as np

from trackcore.errors import FormatError
from trackcore.formats.atomic import atomic_path
from trackcore.formats.rig import (continuous_quaternions, local_matrices, pose_values, rest_world, rig_of,
                                   skin_influences)

METERS = {"m": 1.0, "cm": 0.01, "mm": 0.001}


def _pxr():
    try:
        from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt
    except ImportError:
        raise FormatError("USD needs usd-core: pip install 'trackcore[usd]'") from None
    return Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt


def joint_paths(rig):
    """UsdSkel joint tokens: each joint's path from its root, every name a valid, sibling-unique identifier."""
    from pxr import Tf

    paths, used = [], set()
    for k, name in enumerate(rig.names):
        base = Tf.MakeValidIdentifier(name)
        parent = paths[rig.parents[k]] + "/" if rig.parents[k] >= 0 else ""
        candidate, n = parent + base, 1
        while candidate in used:
            n += 1
            candidate = f"{parent}{base}_{n}"
        used.add(candidate)
        paths.append(candidate)
    return paths


def write(path, motion, skin=None, rate=None):
    """Write ``motion`` as a UsdSkel stage, atomically; ``skin``: a bound mesh or None."""
    Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt = _pxr()
    path = Path(path)
    h, sequence = motion.hierarchy, motion.sequence
    rig = rig_of(h)
    if not len(rig):
        raise FormatError("the figure has no joints to write", path)
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z if h.meta.get("up") == "z" else UsdGeom.Tokens.y)
    if h.units in METERS:
        UsdGeom.SetStageMetersPerUnit(stage, METERS[h.units])
    name = _identifier(h.name)
    root = UsdSkel.Root.Define(stage, f"/{name}")
    stage.SetDefaultPrim(root.GetPrim())
    skeleton = UsdSkel.Skeleton.Define(stage, f"/{name}/Skeleton")
    joints = Vt.TokenArray(joint_paths(rig))
    zero = np.zeros((1, len(h.dofs)))
    rest = local_matrices(h, rig, zero)[0]
    skeleton.CreateJointsAttr(joints)
    skeleton.CreateRestTransformsAttr(_matrices(Vt, Gf, rest))
    skeleton.CreateBindTransformsAttr(_matrices(Vt, Gf, rest_world(h, rig)))
    skeleton.GetPrim().SetCustomDataByKey("trackcore:jointNames", Vt.StringArray(rig.names))
    times = sequence.frame_times(rate)
    if times.size:
        rate = rate or sequence.rate or (1.0 / np.median(np.diff(times)) if times.size > 1 else 1.0)
        animation = UsdSkel.Animation.Define(stage, f"/{name}/Animation")
        animation.CreateJointsAttr(joints)
        UsdSkel.BindingAPI.Apply(skeleton.GetPrim()).CreateAnimationSourceRel().SetTargets([animation.GetPath()])
        _animate(stage, animation, motion, rig, times, rate, Vt)
    if skin is not None:
        _mesh(stage, f"/{name}/Mesh", skin, rig, skeleton, h, UsdGeom, UsdSkel, Vt, Gf, Sdf)
    with atomic_path(path) as temporary:
        _export(stage, temporary, "usda" if path.suffix.lower() == ".usda" else "usdc", path)


def _export(stage, temporary, kind, path):
    """Export the stage; a failure of the system (a full disk) is the OSError it is, with the system's
    reason (usd-core raises one Tf error holding a line per failed write)."""
    from pxr import Tf

    try:
        written = stage.GetRootLayer().Export(temporary, args={"format": kind})
    except Tf.ErrorException as error:
        reason = re.search(r"writing file: ([^'\n]+)", str(error))
        raise OSError(reason.group(1) if reason else "usd-core could not write the stage") from None
    if not written:
        raise FormatError("usd-core could not write the stage", path)


def _identifier(name):
    from pxr import Tf

    return Tf.MakeValidIdentifier(name or "figure")


def _matrices(Vt, Gf, matrices):
    """USD matrices are row-vector: the transpose of ours."""
    return Vt.Matrix4dArray([Gf.Matrix4d(*np.asarray(m).T.reshape(-1).tolist()) for m in matrices])


def _animate(stage, animation, motion, rig, times, rate, Vt):
    local = local_matrices(motion.hierarchy, rig, pose_values(motion, times))
    quaternions = np.stack([continuous_quaternions(local[:, k]) for k in range(len(rig))], axis=1)
    frames = (times - times[0]) * rate
    stage.SetTimeCodesPerSecond(rate)
    stage.SetFramesPerSecond(rate)
    start = float(times[0] * rate)
    stage.SetStartTimeCode(start)
    stage.SetEndTimeCode(start + float(frames[-1]))
    translations = animation.CreateTranslationsAttr()
    rotations = animation.CreateRotationsAttr()
    animation.CreateScalesAttr(Vt.Vec3hArray.FromNumpy(np.ones((len(rig), 3), np.float16)))
    for f, code in enumerate(start + frames):
        translations.Set(Vt.Vec3fArray.FromNumpy(local[f, :, :3, 3].astype(np.float32)), float(code))
        rotations.Set(Vt.QuatfArray.FromNumpy(quaternions[f].astype(np.float32)), float(code))


def _mesh(stage, where, skin, rig, skeleton, h, UsdGeom, UsdSkel, Vt, Gf, Sdf):
    mesh = UsdGeom.Mesh.Define(stage, where)
    faces = np.asarray(skin.faces, dtype=np.int32)
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.asarray(skin.vertices, np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([3] * len(faces)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(faces.reshape(-1)))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    joints, weights = skin_influences(skin, rig, h)
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skeleton.GetPath()])
    binding.CreateJointIndicesPrimvar(False, 4).Set(Vt.IntArray.FromNumpy(joints.astype(np.int32).reshape(-1)))
    binding.CreateJointWeightsPrimvar(False, 4).Set(Vt.FloatArray.FromNumpy(weights.astype(np.float32).reshape(-1)))
    binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1.0))
