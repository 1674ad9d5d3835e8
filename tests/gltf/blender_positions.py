"""Import a glTF file with Blender (the bpy module) and print every bone's world head at given times.

usage: python blender_positions.py FILE.glb TIMES.json OUT.json
TIMES.json holds {"times": [...]} in seconds; OUT.json gets {"bones": [...], "positions":
[time][bone][x, y, z]} in Blender's world (Z up), so the caller compares with its own.
"""

import json
import sys

import bpy


def main(path, times_path, out_path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=path)
    armatures = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
    if len(armatures) != 1:
        raise SystemExit(f"expected one armature, Blender made {len(armatures)}")
    armature = armatures[0]
    scene = bpy.context.scene
    fps = scene.render.fps / scene.render.fps_base
    times = json.load(open(times_path))["times"]
    bones = [bone.name for bone in armature.pose.bones]
    positions = []
    for t in times:
        frame = t * fps
        whole = int(frame // 1)
        scene.frame_set(whole, subframe=frame - whole)
        world = armature.matrix_world
        positions.append([list(world @ armature.pose.bones[name].head) for name in bones])
    json.dump({"bones": bones, "positions": positions, "fps": fps,
               "version": bpy.app.version_string}, open(out_path, "w"))


if __name__ == "__main__":
    main(*sys.argv[1:4])
