"""Make a rig in Blender (the bpy module), animate it in two actions, export it as glTF, and print where
Blender puts every bone's head at every frame of each action.

usage: python blender_export.py OUT.glb OUT.json
OUT.json gets {"fps": ..., "version": ..., "actions": {name: [frame][bone] -> [x, y, z]}} in Blender's
world (Z up), frames from the scene's first to its last.
"""

import json
import math
import sys

import bpy

CHAIN = (("hip", None, (0, 0, 1.0), (0, 0, 1.3)), ("spine", "hip", (0, 0, 1.3), (0, 0.1, 1.7)),
         ("neck", "spine", (0, 0.1, 1.7), (0, 0.1, 1.9)), ("leg", "hip", (0.1, 0, 1.0), (0.1, 0.05, 0.5)))
#: action -> {bone: (rotation axis, largest angle in degrees)}, and how far the hip slides along x
ACTIONS = {"wave": ({"spine": ("x", 40), "neck": ("z", 60), "leg": ("x", -30)}, 0.0),
           "walk": ({"spine": ("z", 70), "neck": ("y", 45), "leg": ("x", 50)}, 0.5)}
FRAMES = range(1, 25)


def main(out, report):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps, scene.frame_start, scene.frame_end = 24, FRAMES[0], FRAMES[-1]
    bpy.ops.object.armature_add(enter_editmode=True)
    armature = bpy.context.object
    bones = armature.data.edit_bones
    for k, (name, parent, head, tail) in enumerate(CHAIN):
        bone = bones[0] if k == 0 else bones.new(name)
        bone.name, bone.head, bone.tail = name, head, tail
        bone.parent = bones[parent] if parent else None
    bpy.ops.object.mode_set(mode="POSE")
    armature.animation_data_create()
    positions = {}
    for name, (turns, slide) in ACTIONS.items():
        action = bpy.data.actions.new(name)
        action.use_fake_user = True
        armature.animation_data.action = action
        for frame in (FRAMES[0], 12, FRAMES[-1]):
            f = (frame - FRAMES[0]) / (FRAMES[-1] - FRAMES[0])
            for bone, (axis, angle) in turns.items():
                pose = armature.pose.bones[bone]
                pose.rotation_mode = "XYZ"
                setattr(pose.rotation_euler, axis, math.radians(angle) * math.sin(f * math.pi))
                pose.keyframe_insert("rotation_euler", frame=frame)
            hip = armature.pose.bones["hip"]
            hip.location = (slide * f, 0.0, 0.0)
            hip.keyframe_insert("location", frame=frame)
        rows = []
        for frame in FRAMES:
            scene.frame_set(frame)
            rows.append({bone.name: list(armature.matrix_world @ bone.head) for bone in armature.pose.bones})
        positions[name] = rows
    bpy.ops.export_scene.gltf(filepath=out, export_format="GLB", export_animation_mode="ACTIONS")
    json.dump({"fps": scene.render.fps, "version": bpy.app.version_string, "actions": positions}, open(report, "w"))


if __name__ == "__main__":
    main(*sys.argv[1:3])
