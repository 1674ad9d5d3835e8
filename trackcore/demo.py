"""The case study of the TRACK paper, end to end on the built-in humanoid, headless.

walking (the model's curves as they are: its feet slide and sink into the floor; the
coach) -> Coach-Trainee correction of heels and toes against the floor, anticipating (the
trainee) -> the compression filter -> files: coach and trainee as BVH and .trk, the
compressed trainee as .trk, PNG plots, a GIF of coach and trainee side by side, and
``report.json`` with the figures. The walking generator's own walk (its default, planted
feet) is made and measured beside it, and a key-framed reach and wave is made with the
keyframe generator. Generators are reached through the plugin manager, like any plugin.
"""

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from trackcore.formats import json_safe
from trackcore.formats.atomic import atomic_writer
from trackcore.sequence import dof_values

FEET = ("l_heel", "l_toe_tip", "r_heel", "r_toe_tip")
LEG_TRACKS = ("r_hip.flexion", "r_knee.flexion", "r_ankle.flexion", "r_toe.flexion")
COMPRESSION_TOLERANCE = "0.5%"  # of the body height, on every joint's position
CORRECTION_ZONE = 0.01  # m: the transition zone above the floor, so the correction is C1 (docs/ik.md)
GIF_FPS = 20
LOOKAHEAD = 0.2  # s: the correction anticipates (docs/ik.md: 10x smaller velocity jumps than hard switching)

# key poses of the reach and wave: DOF -> [(time s, degrees), ...]
REACH_AND_WAVE = {
    "r_shoulder.flexion": [(0, 0), (1, 80), (2, 80), (2.6, 20), (5.5, 20), (6.2, 0)],
    "r_elbow.flexion": [(0, 5), (1, 20), (2, 20), (2.6, 60), (5.5, 60), (6.2, 5)],
    "r_shoulder.abduction": [(0, 0), (2, 0), (2.6, 150), (5.5, 150), (6.2, 0)],
    "r_wrist.flexion": [(0, 0), (2.6, 0)] + [(2.9 + 0.5 * k, 35 if k % 2 else -35) for k in range(6)]
                       + [(6.2, 0)],
    "thorax.torsion": [(0, 0), (1, -12), (2, -12), (2.6, 0), (6.2, 0)],
    "head.lateral": [(0, 0), (2.6, 0), (3.4, 8), (5.5, 8), (6.2, 0)],
    "l_shoulder.abduction": [(0, 0), (1, 6), (6.2, 0)],
}


@dataclass
class Result:
    """What the demo made: files by role, and the report's figures."""

    out: Path
    files: dict = field(default_factory=dict)
    report: dict = field(default_factory=dict)


def _frames(motion):
    h, seq = motion.hierarchy, motion.sequence
    times = seq.frame_times()
    return times, dof_values(h, seq, times)


def foot_figures(motion):
    """Deepest penetration of the floor by heels and toe tips (m, >= 0), the frames below it, and
    the longest a heel or toe tip slid while touching the floor."""
    from trackcore.kinematics import positions

    _, values = _frames(motion)
    heights = positions(motion.hierarchy, values, FEET)[:, :, 1]
    return {"deepest_penetration_m": float(max(0.0, -heights.min())),
            "frames_below_floor": int((heights < -1e-4).any(axis=1).sum()),
            "largest_slide_on_floor_m": support_slip(motion)}


def support_slip(motion, threshold=1e-3):
    """Largest slide (m) of a heel or toe tip while it is within ``threshold`` of the floor, per contact."""
    from trackcore.kinematics import positions

    _, values = _frames(motion)
    worst = 0.0
    for side in ("l", "r"):
        feet = positions(motion.hierarchy, values, [f"{side}_heel", f"{side}_toe_tip"])
        down = feet[:, :, 1].min(axis=1) < threshold
        edges = np.flatnonzero(np.diff(down.astype(np.int8))) + 1
        bounds = np.r_[0, edges, down.size]
        for start, end in zip(bounds[:-1], bounds[1:]):
            if not down[start]:
                continue
            for k in range(2):
                on = feet[start:end, k, 1] < threshold
                if on.any():
                    points = feet[start:end, k][on][:, [0, 2]]
                    worst = max(worst, float(np.linalg.norm(points - points[0], axis=1).max()))
    return worst


def largest_jump(motion):
    """The largest change of a joint angle's velocity from one frame to the next (rad/s, per frame)."""
    from trackcore.jumps import velocity_jumps

    h = motion.hierarchy
    times, values = _frames(motion)
    return float(velocity_jumps(times, values[:, h.rotational]).max())


def _walk(figure, speed, duration, rate, feet):
    from trackcore.generator import create
    from trackcore.sequence import Motion, record

    generator = create("walking", figure, {"speed": speed, "feet": feet})
    sequence = record(generator, duration, rate)
    return generator, Motion(figure, sequence, source="walking",
                             meta={"generator": "walking", "feet": feet, "frame_time": 1.0 / rate})


def _correct(coach):
    """The trainee (a Motion) and the correction's figures: its floor, zone and lookahead, before and
    after, and the largest velocity jump of its correction where constraints come or go, beside that
    of hard switching (the same floor, no zone, online)."""
    from trackcore.constraints import floor
    from trackcore.correct import coach_trainee
    from trackcore.jumps import boundary_jumps
    from trackcore.sequence import Motion

    correction = coach_trainee(coach.sequence, coach.hierarchy, [floor(0.0, CORRECTION_ZONE)], list(FEET),
                               lookahead=LOOKAHEAD)
    hard = coach_trainee(coach.sequence, coach.hierarchy, [floor(0.0)], list(FEET))
    trainee = Motion(coach.hierarchy, correction.sequence, source="coach_trainee",
                     meta={**coach.meta, "corrected": "floor, heels and toe tips"})
    smooth, abrupt = boundary_jumps(correction), boundary_jumps(hard)
    jumps = {"correction_rad_s": smooth["correction"], "hard_switching_rad_s": abrupt["correction"],
             "times_smaller": abrupt["correction"] / smooth["correction"] if smooth["correction"] else None,
             "trainee_rad_s": smooth["trainee"], "coach_rad_s": smooth["coach"]}
    return trainee, {"floor_m": 0.0, "zone_m": CORRECTION_ZONE, "lookahead_s": LOOKAHEAD,
                     **correction.summary("m"), "velocity_jump_per_frame": jumps}


def _compress(motion):
    """The compressed Motion and its figures."""
    from trackcore.compress import compress_motion
    from trackcore.display import in_degrees, resolve_tolerance

    tolerance = resolve_tolerance(motion.hierarchy, motion.sequence.names, COMPRESSION_TOLERANCE, "position")
    compressed, measured = compress_motion(motion, tolerance, metric="position")
    return compressed, {"tolerance": f"{COMPRESSION_TOLERANCE} of the body height ({tolerance * 1000:.1f} mm) "
                                     "on every joint's position", **in_degrees(measured.figures(motion.hierarchy))}


def _plots(out, coach, trainee, compressed, planted):
    """Track and path pictures; returns name -> path."""
    from trackcore import plot

    files = {}
    pairs = {"coach": coach, "trainee": trainee}
    files["tracks: coach vs trainee"] = plot.plot_tracks(
        {**pairs, "planted walk": planted}, dofs=list(LEG_TRACKS), out=out / "tracks_coach_vs_trainee.png",
        keys=False, title="hip, knee, ankle and toe flexion: coach (the model), trainee (corrected) "
                          "and the generator's planted walk")["out"]
    files["tracks: compressed keys"] = plot.plot_tracks(
        {"trainee": trainee, "compressed": compressed}, dofs=list(LEG_TRACKS),
        out=out / "tracks_compressed.png", title="the trainee and its compressed keys")["out"]
    heels = {f"{label} {foot}": path for label, motion in {**pairs, "planted walk": planted}.items()
             for foot, path in _foot_paths(motion).items()}
    files["foot path"] = plot.plot_paths(heels, out=out / "foot_path.png", plane="zy", width=1200, height=500,
                                         title="right heel and toe tip seen from the side (floor at y = 0)")["out"]
    return files


def _side_by_side_gif(out, coach, trainee):
    """The coach and the trainee walking side by side, seen from the side, as a looping GIF."""
    from trackcore.render import render_side_by_side, sample_times

    path = out / "coach_trainee.gif"
    render_side_by_side([coach, trainee], path, sample_times(coach.sequence, GIF_FPS), size=(960, 360), fps=GIF_FPS,
                        titles=["coach: the model's curves", "trainee: heels and toes corrected"])
    return str(path)


def _foot_paths(motion):
    from trackcore.kinematics import positions

    _, values = _frames(motion)
    world = positions(motion.hierarchy, values, ["r_heel", "r_toe_tip"])
    return {"r_heel": world[:, 0], "r_toe_tip": world[:, 1]}


def _reach_and_wave(out, figure, rate):
    from trackcore.generator import create
    from trackcore.sequence import Motion, record

    keys = out / "reach_wave_keys.toml"
    with atomic_writer(keys, "w") as handle:
        handle.write("# key poses of the reach and wave: DOF = [[time s, degrees], ...]\n[keys]\n")
        for dof, pairs in REACH_AND_WAVE.items():
            handle.write(f'"{dof}" = [{", ".join(f"[{t:g}, {v:g}]" for t, v in pairs)}]\n')
    generator = create("keyframe", figure, {"keys": str(keys), "slope": "clamped"})
    sequence = record(generator, generator.duration, rate)
    return keys, Motion(figure, sequence, source="keyframe", meta={"generator": "keyframe", "frame_time": 1 / rate})


def run(out="track-demo", speed=1.2, duration=4.0, rate=100.0, progress=None):
    """Make everything into ``out``; ``progress(text)`` is told each stage. Returns a Result."""
    from trackcore import formats
    from trackcore.figure import humanoid

    say = progress or (lambda text: None)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    result = Result(out)
    started = time.perf_counter()
    seconds = {}
    figure = humanoid()

    def stage(name, began):
        seconds[name] = round(time.perf_counter() - began, 3)

    say("walking (the model's curves: the coach)")
    began = time.perf_counter()
    generator, coach = _walk(figure, speed, duration, rate, "model")
    _, planted = _walk(figure, speed, duration, rate, "planted")
    stage("walking", began)
    say(f"Coach-Trainee correction of heels and toes against the floor, anticipating {LOOKAHEAD:g} s")
    began = time.perf_counter()
    trainee, correction = _correct(coach)
    stage("correction", began)
    say("compression filter")
    began = time.perf_counter()
    compressed, compression = _compress(trainee)
    stage("compression", began)
    say("writing files and plots")
    began = time.perf_counter()
    for role, motion in (("coach", coach), ("trainee", trainee)):
        for ext in (".bvh", ".trk"):
            formats.write(out / f"{role}{ext}", motion)
            result.files[f"{role} {ext[1:]}"] = str(out / f"{role}{ext}")
    formats.write(out / "trainee_compressed.trk", compressed)
    result.files["trainee compressed trk"] = str(out / "trainee_compressed.trk")
    formats.write(out / "walk_planted.bvh", planted)
    result.files["planted walk bvh"] = str(out / "walk_planted.bvh")
    result.files.update(_plots(out, coach, trainee, compressed, planted))
    result.files["coach and trainee gif"] = _side_by_side_gif(out, coach, trainee)
    keys, wave = _reach_and_wave(out, figure, rate)
    result.files["reach and wave keys"] = str(keys)
    for ext in (".bvh", ".trk"):
        formats.write(out / f"reach_wave{ext}", wave)
        result.files[f"reach and wave {ext[1:]}"] = str(out / f"reach_wave{ext}")
    stage("files", began)
    timing = generator.timing()
    result.report = {
        "figure": {"name": figure.name, "height_m": figure.meta.get("height"), "ht_m": generator.ht},
        "walk": {"speed_m_s": generator.speed, "rv": generator.rv, "cycle_s": timing.cycle,
                 "support_s": timing.support, "stride_m": timing.relative_length * generator.ht,
                 "duration_s": coach.sequence.duration, "rate_hz": rate,
                 "frames": int(coach.sequence.frame_times().size)},
        "coach": foot_figures(coach),
        "correction": correction,
        "trainee": foot_figures(trainee),
        "compression": compression,
        "planted_walk": {**foot_figures(planted), "largest_velocity_jump_rad_s": largest_jump(planted),
                         "note": "the walking generator's own walk (feet = planted, its default), for comparison"},
        "seconds": {**seconds, "total": round(time.perf_counter() - started, 3)},
    }
    report = out / "report.json"
    with atomic_writer(report, "w") as handle:
        json.dump(json_safe(result.report), handle, indent=2, allow_nan=False)
        handle.write("\n")
    result.files["report"] = str(report)
    return result
