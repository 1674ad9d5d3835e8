"""Pictures of a motion without a browser: the skeleton (and a skinned mesh) drawn with matplotlib's Agg
canvas, written as PNG (one pose), GIF or MP4 (imageio).

The camera is orthographic, looking at the figure horizontally: ``side`` from its right (it walks
left to right), ``front`` from in front of it, ``orbit`` once round it over the clip. The view
frames every pose of the clip, so the figure moves across a still floor. Bones are drawn from
each joint (and end site) to its parent; a mesh is drawn face by face, far ones first, shaded
by the light of the camera.
"""

import contextlib
import math
import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from trackcore.errors import ParameterError
from trackcore.kinematics import forward
from trackcore.formats.budget import check_fits
from trackcore.sequence import Motion, Sequence, dof_values, frame_count

CAMERAS = ("side", "front", "orbit")
FORMATS = (".png", ".gif", ".mp4")
BACKGROUND = "#f4f1ea"
BONE, JOINT, FLOOR, SKIN = "#23395d", "#c0392b", "#b9b2a3", np.array([0.80, 0.62, 0.50])


@dataclass(frozen=True)
class View:
    """Where the camera looks from at each frame: azimuth (radians, 0 = in front, -pi/2 = the right)."""

    azimuths: np.ndarray

    @classmethod
    def of(cls, camera, count):
        if camera not in CAMERAS:
            raise ParameterError(f"--camera must be one of {', '.join(CAMERAS)}, not {camera!r}")
        if camera == "orbit":
            return cls(-math.pi / 2 + 2 * math.pi * np.arange(count) / max(count, 1))
        return cls(np.full(count, -math.pi / 2 if camera == "side" else 0.0))

    def axes(self, k):
        """(right, toward the camera) unit vectors of frame ``k``; up is +Y."""
        a = self.azimuths[k]
        return np.array([math.cos(a), 0.0, -math.sin(a)]), np.array([math.sin(a), 0.0, math.cos(a)])


def sample_times(sequence: Sequence, fps: float, frames: np.ndarray | None = None,
                 bytes_per_frame: int = 0) -> np.ndarray:
    """Output frame times at ``fps`` over the motion, or over its frame numbers ``frames`` (at its rate);
    refused before they are made when that many frames of ``bytes_per_frame`` would not fit in memory."""
    times = sequence.frame_times()
    if not times.size:
        raise ParameterError("the motion has no frames to draw")
    if frames is not None:
        if not len(frames):
            raise ParameterError(f"--frames selects none of the {times.size} frames")
        times = times[frames]
    if times.size == 1:
        return times
    count = frame_count(times[-1] - times[0], fps, "--fps")
    check_fits(count, bytes_per_frame + times.itemsize, f"--fps {fps:g}")
    return times[0] + np.arange(count) / fps


def _segments(hierarchy):
    """Node index pairs (child, parent) of the bones to draw: every joint and site to its joint."""
    from trackcore.formats.rig import rig_of

    rig = rig_of(hierarchy)
    pairs = [(rig.nodes[k], rig.nodes[p]) for k, p in enumerate(rig.parents) if p >= 0]
    return rig.nodes, np.array(pairs, dtype=np.int64).reshape(-1, 2)


@dataclass(frozen=True)
class _Panel:
    """One figure to draw: its nodes' world positions per frame, the nodes and bones drawn, its meshes."""

    points: np.ndarray
    joints: np.ndarray
    bones: np.ndarray
    meshes: np.ndarray | None
    faces: np.ndarray | None
    title: str | None

    @classmethod
    def of(cls, motion, times, skin=None, title=None):
        h = motion.hierarchy
        values = dof_values(h, motion.sequence, times)
        joints, bones = _segments(h)
        meshes = None if skin is None else np.stack([skin.deform(v) for v in values])
        return cls(forward(h, values)[:, :, :3, 3], joints, bones, meshes, None if skin is None else skin.faces, title)


def render(motion: Motion, out: str | os.PathLike, times: np.ndarray, size: tuple[int, int] = (640, 480),
           camera: str = "side", skin: object = None, fps: float = 25.0,
           progress: Callable[[int, int], None] | None = None) -> int:
    """Draw ``motion`` at ``times`` into ``out`` (.png: the first time only, .gif, .mp4); return frames drawn."""
    return render_side_by_side([motion], out, times, size, camera, [skin], fps, progress)


def render_side_by_side(motions: list[Motion], out: str | os.PathLike, times: np.ndarray,
                        size: tuple[int, int] = (640, 480), camera: str = "side", skins: list | None = None,
                        fps: float = 25.0, progress: Callable[[int, int], None] | None = None,
                        titles: list[str] | None = None) -> int:
    """Draw motions in panels side by side, one view and one scale for all (a coach and its trainee)."""
    from pathlib import Path

    suffix = Path(out).suffix.lower()
    if suffix not in FORMATS:
        raise ParameterError(f"--out must end in {', '.join(FORMATS)}, not {suffix or '(nothing)'!r}")
    if suffix == ".png":
        times = times[:1]
    skins = skins or [None] * len(motions)
    titles = titles or [None] * len(motions)
    panels = [_Panel.of(m, times, s, t) for m, s, t in zip(motions, skins, titles)]
    view = View.of(camera, len(times))
    painter = _Painter(size, _bounds(panels, view), panels)
    with _writer(out, suffix, fps) as write:
        for k in range(len(times)):
            write(painter.draw(k, *view.axes(k)))
            if progress:
                progress(k + 1, len(times))
    return len(times)


def _bounds(panels, view):
    """The view's (left, right, bottom, top) holding every point of every panel and frame, with a margin."""
    every = np.concatenate([p.points[:, p.joints].reshape(-1, 3) for p in panels]
                           + [p.meshes.reshape(-1, 3) for p in panels if p.meshes is not None])
    across = []
    for k in np.unique(np.linspace(0, len(view.azimuths) - 1, min(len(view.azimuths), 64)).astype(int)):
        right, _ = view.axes(k)
        across.append(every @ right)
    across = np.concatenate(across)
    up = np.r_[every[:, 1], 0.0]  # the floor stays in view
    left, right_edge, bottom, top = across.min(), across.max(), up.min(), up.max()
    margin = 0.08 * max(right_edge - left, top - bottom, 1e-9)
    return left - margin, right_edge + margin, bottom - margin, top + margin


class _Painter:
    """One matplotlib figure, a panel per motion, reused for every frame; :meth:`draw` gives RGB pixels."""

    def __init__(self, size, bounds, panels):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        width, height = size
        self.panels = panels
        self.figure = Figure(figsize=(width / 100, height / 100), dpi=100, facecolor=BACKGROUND)
        self.canvas = FigureCanvasAgg(self.figure)
        self.artists = [self._panel(k, width / len(panels), height, bounds) for k in range(len(panels))]

    def _panel(self, k, width, height, bounds):
        from matplotlib.collections import LineCollection, PolyCollection

        count = len(self.panels)
        ax = self.figure.add_axes([k / count, 0, 1 / count, 1])
        ax.set_axis_off()
        left, right, bottom, top = bounds
        scale = max((right - left) / width, (top - bottom) / height)  # equal units on both axes
        centre = ((left + right) / 2, (bottom + top) / 2)
        ax.set_xlim(centre[0] - scale * width / 2, centre[0] + scale * width / 2)
        ax.set_ylim(centre[1] - scale * height / 2, centre[1] + scale * height / 2)
        ax.axhline(0.0, color=FLOOR, linewidth=2, zorder=0)
        if self.panels[k].title:
            ax.text(0.5, 0.97, self.panels[k].title, transform=ax.transAxes, ha="center", va="top",
                    color=BONE, fontsize=12)
        skin = PolyCollection([], zorder=1, edgecolors="none")
        bones = LineCollection([], colors=BONE, linewidths=3, zorder=2, capstyle="round")
        joints = ax.scatter([], [], s=14, color=JOINT, zorder=3)
        for artist in (skin, bones):
            ax.add_collection(artist)
        return skin, bones, joints

    def draw(self, k, right, toward):
        for panel, (skin, bones, joints) in zip(self.panels, self.artists):
            points = panel.points[k]
            flat = np.column_stack([points @ right, points[:, 1]])
            bones.set_segments(flat[panel.bones] if len(panel.bones) else [])
            joints.set_offsets(flat[panel.joints])
            if panel.meshes is not None:
                _shade(skin, panel.meshes[k][panel.faces], right, toward)
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[:, :, :3].copy()


def _shade(collection, corners, right, toward):
    """Faces drawn far ones first, lit from the camera."""
    order = np.argsort((corners @ toward).mean(axis=1))
    corners = corners[order]
    normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    length = np.linalg.norm(normal, axis=1)
    light = np.abs(normal @ toward) / np.where(length > 0, length, 1)
    shade = (0.35 + 0.65 * light)[:, None] * SKIN
    collection.set_verts(np.stack([corners @ right, corners[:, :, 1]], axis=2))
    collection.set_facecolor(np.column_stack([shade, np.ones(len(order))]))


@contextlib.contextmanager
def _writer(out, suffix, fps):
    """A function taking frames into ``out``, written atomically: one PNG, or a GIF or MP4 (imageio)."""
    from trackcore.formats.atomic import atomic_path

    with atomic_path(out) as temporary:
        target, written = _target(temporary, suffix, fps), []

        def write(frame):
            target.append_data(frame)
            written.append(True)

        try:
            yield write
        finally:
            target.close()
        if suffix == ".mp4":
            _check_complete(temporary, len(written))


def _check_complete(path, frames):
    """Raise OSError unless the MP4 at ``path`` holds its ``frames``: ffmpeg, a process of its own, may fail
    to write (a full disk) and imageio does not say so, leaving a cut file."""
    import imageio_ffmpeg

    try:
        found, _ = imageio_ffmpeg.count_frames_and_secs(path)
    except (RuntimeError, OSError):
        found = None
    if found != frames:
        raise OSError("ffmpeg could not write the whole MP4 (is the disk full?)")


def _target(path, suffix, fps):
    if suffix == ".png":
        return _PNG(path)
    if suffix == ".gif":
        return _GIF(path, fps)
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401  (the ffmpeg binary imageio's MP4 writer runs)
    except ImportError:
        raise ParameterError("MP4 needs imageio and imageio-ffmpeg: pip install 'trackcore[render]'") from None
    return imageio.get_writer(path, format="FFMPEG", mode="I", fps=fps, codec="libx264",
                              pixelformat="yuv420p", macro_block_size=2, ffmpeg_log_level="error")


class _GIF:
    """Frames of an animated GIF, looping, through Pillow (the library imageio's GIF plugin drives),
    each mapped at once onto one palette made of the drawing's own colours and their blends: 28 times
    faster than imageio, which has Pillow choose a palette per frame (docs/architecture.md), steady
    colours, and one byte per pixel kept."""

    def __init__(self, path, fps):
        self.path, self.fps, self.frames = path, fps, []
        self.palette = _palette()

    def append_data(self, frame):
        from PIL import Image

        self.frames.append(Image.fromarray(frame).quantize(palette=self.palette, dither=Image.Dither.NONE))

    def close(self):
        if self.frames:
            self.frames[0].save(self.path, format="GIF", save_all=True, append_images=self.frames[1:], loop=0,
                                duration=round(1000.0 / self.fps), optimize=False)


def _palette():
    """A Pillow palette image: every drawing colour, the skin's shades, and their blends with the background."""
    from matplotlib.colors import to_rgb
    from PIL import Image

    background = np.array(to_rgb(BACKGROUND))
    inks = [np.array(to_rgb(c)) for c in (BONE, JOINT, FLOOR)] + [SKIN * s for s in np.linspace(0.35, 1.0, 14)]
    colours = [background + (ink - background) * w for ink in inks for w in np.linspace(0.0, 1.0, 12)]
    colours += [SKIN * s + (np.array(to_rgb(BONE)) - SKIN * s) * w for s in (0.5, 0.8, 1.0) for w in (0.33, 0.66)]
    table = np.clip(np.round(np.array(colours[:256]) * 255), 0, 255).astype(np.uint8)
    palette = Image.new("P", (1, 1))
    palette.putpalette(table.reshape(-1).tolist() + [0] * (768 - table.size))
    return palette


class _PNG:
    """The one frame of a still picture, saved as PNG by matplotlib."""

    def __init__(self, path):
        self.path, self.frame = path, None

    def append_data(self, frame):
        self.frame = frame

    def close(self):
        from matplotlib.image import imsave

        if self.frame is not None:
            imsave(self.path, self.frame, format="png")
