"""The arm's animation (GIF) from a recording's /arm/markers, for users without Foxglove.

It draws what the sim drew (arm_sim.markers): the links, the motors and their rotor marks, and the reference's
ghost, frame by frame in simulated time, so it needs neither the system's code nor its parameters. A planar arm
(every point at y = 0) is drawn in its x-z plane, any other in 3D. Off by default (`--animation`): writing a
GIF costs seconds.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

MAX_FRAMES = 200
FPS = 15


def marker_frames(bag) -> list[tuple[float, dict[str, np.ndarray]]]:
    """[(t [s], {namespace: (n, 3) points})] of /arm/markers: each arm frame with the ghost of its stamp, if any."""
    frames: dict[int, dict[str, np.ndarray]] = {}
    for _, message in bag.messages.get("/arm/markers", []):
        for marker in message.markers:
            stamp = int(marker.header.stamp.sec) * 1_000_000_000 + int(marker.header.stamp.nanosec)
            frames.setdefault(stamp, {}).setdefault(marker.ns, np.array([[p.x, p.y, p.z] for p in marker.points]))
    return [(stamp * 1e-9, frames[stamp]) for stamp in sorted(frames) if "links" in frames[stamp]]


def write_animation(recording: Path, out: Path, max_frames: int = MAX_FRAMES, fps: int = FPS) -> Path | None:
    """Write the GIF to `out`; None when the recording has no /arm/markers (display_hz = 0, or no geometry)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    from arm_recording.bag_reader import read_bag
    frames = marker_frames(read_bag(recording, topics=["/arm/markers"]))
    if not frames:
        return None
    frames = frames[::max(1, int(np.ceil(len(frames) / max_frames)))]
    every = np.vstack([p for _, f in frames for p in f.values() if len(p)])
    planar = bool(np.all(np.abs(every[:, 1]) < 1e-9))
    lo, hi = every.min(axis=0), every.max(axis=0)
    pad = 0.1 * max(float(np.max(hi - lo)), 1e-3)
    fig = plt.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection=None if planar else "3d")
    axes = (0, 2) if planar else (0, 1, 2)
    for setter, i in zip((ax.set_xlim, ax.set_ylim) + (() if planar else (ax.set_zlim,)), axes):
        setter(lo[i] - pad, hi[i] + pad)
    if planar:
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]"), ax.set_ylabel("z [m]")
    ghost, = ax.plot(*([[]] * len(axes)), color="tab:green", alpha=0.4, lw=4, label="reference")
    links, = ax.plot(*([[]] * len(axes)), color="slategray", lw=4, label="arm")
    motors, = ax.plot(*([[]] * len(axes)), "o", color="tab:orange", ms=9)
    marks = ax.plot(*([[]] * len(axes)), color="k", lw=1.5)[0]
    title = ax.set_title("")
    ax.legend(loc="upper right")

    def draw(line, points):
        coords = [points[:, i] for i in axes] if len(points) else [[]] * len(axes)
        line.set_data(coords[0], coords[1])
        if not planar:
            line.set_3d_properties(coords[2])

    def update(index):
        t, frame = frames[index]
        draw(links, frame["links"])
        draw(motors, frame.get("motors", np.zeros((0, 3))))
        draw(ghost, frame.get("reference", np.zeros((0, 3))))
        rotor = frame.get("rotor_marks", np.zeros((0, 3)))
        # pairs (centre, mark) as one line broken by NaN rows
        broken = np.insert(rotor, range(2, len(rotor), 2), np.nan, axis=0) if len(rotor) else rotor
        draw(marks, broken)
        title.set_text(f"t = {t:.2f} s")
        return links, motors, ghost, marks, title

    out.parent.mkdir(parents=True, exist_ok=True)
    FuncAnimation(fig, update, frames=len(frames), blit=False).save(out, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return out
