"""The arm's animation (GIF) from a recording's /arm/markers, for users without Foxglove.

It draws what the sim drew (arm_sim.marker_cdr): the links, the motors and their rotor marks, and the reference's
ghost, frame by frame in simulated time, so it needs neither the system's code nor its parameters. A planar arm
(every point within 1 nm of y = 0) is drawn in its x-z plane, any other in 3D, the view fitted to every frame's points with a
margin of a tenth of their largest extent. At most MAX_FRAMES frames, evenly spaced, at FPS frames a second.
Off by default (`--animation`): writing a GIF costs seconds.

The look (STYLE): the links slate gray and 4 pt wide, the motors orange dots, each rotor's mark a thin black line
from its centre, the reference's ghost green at 40 % opacity and as wide as the links; the title is the frame's
simulated time.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

MAX_FRAMES = 200
FPS = 15
STYLE = {
    "reference": {"color": "tab:green", "alpha": 0.4, "lw": 4, "label": "reference"},
    "links": {"color": "slategray", "lw": 4, "label": "arm"},
    "motors": {"color": "tab:orange", "marker": "o", "ls": "none", "ms": 9},
    "rotor_marks": {"color": "k", "lw": 1.5},
}
NONE = np.zeros((0, 3))


def marker_frames(bag) -> list[tuple[float, dict[str, np.ndarray]]]:
    """[(t [s], {namespace: (n, 3) points})] of /arm/markers: each arm frame with the ghost of its stamp, if any."""
    frames: dict[int, dict[str, np.ndarray]] = {}
    for _, message in bag.messages.get("/arm/markers", []):
        for marker in message.markers:
            stamp = int(marker.header.stamp.sec) * 1_000_000_000 + int(marker.header.stamp.nanosec)
            frames.setdefault(stamp, {}).setdefault(marker.ns, np.array([[p.x, p.y, p.z] for p in marker.points]))
    return [(stamp * 1e-9, frames[stamp]) for stamp in sorted(frames) if "links" in frames[stamp]]


def evenly_spaced(frames: list, max_frames: int) -> list:
    """Every k-th frame from the first, k = ⌈len(frames) / max_frames⌉: at most max_frames of them."""
    return frames[::max(1, int(np.ceil(len(frames) / max_frames)))]


def rotor_lines(marks: np.ndarray) -> np.ndarray:
    """The rotor marks' (centre, mark) pairs as one line broken by a NaN row after each pair."""
    return np.insert(marks, range(2, len(marks), 2), np.nan, axis=0) if len(marks) else marks


class ArmDrawing:
    """The axes of the animation and its artists; `draw(i)` shows frame i."""

    def __init__(self, fig, frames: list[tuple[float, dict[str, np.ndarray]]]):
        self.frames = frames
        every = np.vstack([p for _, f in frames for p in f.values() if len(p)])
        self.planar = bool(np.all(np.abs(every[:, 1]) < 1e-9))
        self.axes = (0, 2) if self.planar else (0, 1, 2)
        self.ax = ax = fig.add_subplot(projection=None if self.planar else "3d")
        lo, hi = every.min(axis=0), every.max(axis=0)
        pad = 0.1 * max(float(np.max(hi - lo)), 1e-3)
        for setter, i in zip((ax.set_xlim, ax.set_ylim, getattr(ax, "set_zlim", None)), self.axes):
            setter(lo[i] - pad, hi[i] + pad)
        if self.planar:
            ax.set_aspect("equal")
            ax.set_xlabel("x [m]")
            ax.set_ylabel("z [m]")
        empty = [[]] * len(self.axes)
        self.lines = {ns: ax.plot(*empty, **style)[0] for ns, style in STYLE.items()}
        self.title = ax.set_title("")
        ax.legend(loc="upper right")

    def draw(self, index: int):
        t, frame = self.frames[index]
        for ns, line in self.lines.items():
            points = frame.get(ns, NONE)
            self._show(line, rotor_lines(points) if ns == "rotor_marks" else points)
        self.title.set_text(f"t = {t:.2f} s")
        return (*self.lines.values(), self.title)

    def _show(self, line, points: np.ndarray) -> None:
        coords = [points[:, i] for i in self.axes] if len(points) else [[]] * len(self.axes)
        line.set_data(coords[0], coords[1])
        if not self.planar:
            line.set_3d_properties(coords[2])


def write_animation(recording: Path, out: Path, max_frames: int = MAX_FRAMES, fps: int = FPS) -> Path | None:
    """Write the GIF to `out`; None when the recording has no /arm/markers (display_hz = 0, or no geometry)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    from arm_analysis import report_writer
    from arm_recording.bag_reader import read_bag
    frames = marker_frames(read_bag(recording, topics=["/arm/markers"]))
    if not frames:
        return None
    frames = evenly_spaced(frames, max_frames)
    fig = report_writer.figure(figsize=(5, 5))
    drawing = ArmDrawing(fig, frames)
    out.parent.mkdir(parents=True, exist_ok=True)
    FuncAnimation(fig, drawing.draw, frames=len(frames), blit=False).save(out, writer=PillowWriter(fps=fps))
    return out
