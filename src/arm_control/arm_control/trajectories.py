"""Joint-space references without ROS: a quintic point to point, and a trajectory read from a file.

Quintic from q0 at t0 to q1 at t0 + T, at rest at both ends (zero velocity and acceleration), with s = (t − t0)/T:

    q(t) = q0 + (q1 − q0) (10 s³ − 15 s⁴ + 6 s⁵),    peak |q̇| = 15/8 |Δq|/T,    peak |q̈| = 10/√3 |Δq|/T²

held at q0 before t0 and at q1 after. A file trajectory: one row per time, t then the positions (CSV, or YAML),
joined by a clamped cubic spline: C², through every row, at rest at the first and last rows (q̇ = 0 there);
velocities and accelerations are the spline's derivatives (accelerations piecewise linear). Before the first
row and after the last the positions hold, at rest.

CSV: comma-separated rows of numbers, optionally under a header ``t, NAME, NAME …`` naming the joints.
YAML: either a list of rows, or ``{joints: [NAME, …], points: [[t, q…], …]}``.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class TrajectoryError(ValueError):
    """A trajectory file that cannot be used: one line naming the file, the row or field, and what is allowed."""


@dataclass(frozen=True)
class Quintic:
    start: np.ndarray       # q0 [rad or m]
    goal: np.ndarray        # q1
    t0: float               # s
    duration: float         # T [s], > 0

    def __post_init__(self):
        if not self.duration > 0.0:
            raise ValueError(f"a quintic needs a duration > 0 s, got {self.duration!r}")
        object.__setattr__(self, "start", np.asarray(self.start, dtype=float))
        object.__setattr__(self, "goal", np.asarray(self.goal, dtype=float))

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) at time t."""
        s = min(max((t - self.t0) / self.duration, 0.0), 1.0)
        step = self.goal - self.start
        shape = s ** 3 * (10.0 - 15.0 * s + 6.0 * s * s)
        rate = 30.0 * s * s * (1.0 - s) ** 2 / self.duration
        curvature = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / self.duration ** 2
        return self.start + step * shape, step * rate, step * curvature


def quintic_duration(start, goal, velocity_limit, acceleration_limit=None) -> float:
    """The shortest T whose quintic keeps every joint within its velocity (and acceleration) limit [s]."""
    step = np.abs(np.asarray(goal, dtype=float) - np.asarray(start, dtype=float))
    T = np.max(15.0 / 8.0 * step / np.asarray(velocity_limit, dtype=float))
    if acceleration_limit is not None:
        T = max(T, np.max(np.sqrt(10.0 / math.sqrt(3.0) * step / np.asarray(acceleration_limit, dtype=float))))
    return float(T)


class FileTrajectory:
    """Rows (t_i, q_i) joined by a clamped cubic spline (module docstring)."""

    def __init__(self, times, positions, joint_names=None, source: str = "<rows>"):
        from scipy.interpolate import CubicSpline
        self.times = np.asarray(times, dtype=float)
        self.positions = np.asarray(positions, dtype=float).reshape(len(self.times), -1)
        self.joint_names = None if joint_names is None else tuple(joint_names)
        self.source = source
        _check_rows(self.times, self.positions, source)
        self._spline = CubicSpline(self.times, self.positions, bc_type="clamped", axis=0)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) at time t: the spline inside the rows' span, the end rows held at rest outside."""
        if t <= self.times[0] or t >= self.times[-1]:
            rest = np.zeros(self.positions.shape[1])
            return (self.positions[0] if t <= self.times[0] else self.positions[-1]).copy(), rest, rest.copy()
        return self._spline(t), self._spline(t, 1), self._spline(t, 2)

    def check_limits(self, lower, upper) -> None:
        """TrajectoryError naming the first row and joint whose position lies outside [lower, upper]."""
        lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        bad = (self.positions < lower) | (self.positions > upper)
        if bad.any():
            row, joint = np.argwhere(bad)[0]
            name = self.joint_names[joint] if self.joint_names else f"column {joint + 2}"
            raise TrajectoryError(f"{self.source}: row {row + 1}, {name}: {self.positions[row, joint]:g} is outside "
                                  f"the joint's limits (allowed: [{lower[joint]:g}, {upper[joint]:g}])")


def _check_rows(times, positions, source: str) -> None:
    if len(times) < 2:
        raise TrajectoryError(f"{source}: {len(times)} rows (allowed: at least 2 rows of t and positions)")
    if positions.shape[1] == 0:
        raise TrajectoryError(f"{source}: no position columns (allowed: t, then one position per joint)")
    if not (np.all(np.isfinite(times)) and np.all(np.isfinite(positions))):
        row = int(np.argwhere(~np.isfinite(np.column_stack([times, positions])).all(axis=1))[0][0])
        raise TrajectoryError(f"{source}: row {row + 1}: a value is not finite (allowed: finite numbers)")
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        row = int(np.argmax(steps <= 0.0)) + 2
        raise TrajectoryError(f"{source}: row {row}: t = {times[row - 1]:g} does not increase "
                              f"(allowed: strictly increasing times)")


def load_trajectory(path, joint_names=None) -> FileTrajectory:
    """The trajectory in a .csv, .yaml or .yml file. With `joint_names`, a file naming its joints has its
    columns put in that order (and must name every one of them); a file without names must have one column
    per joint."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise TrajectoryError(f"{path}: cannot be read ({error.strerror}) (allowed: a readable .csv or .yaml file)") \
            from None
    if path.suffix.lower() == ".csv":
        names, rows = _csv_rows(text, path)
    elif path.suffix.lower() in (".yaml", ".yml"):
        names, rows = _yaml_rows(text, path)
    else:
        raise TrajectoryError(f"{path}: suffix {path.suffix!r} (allowed: .csv, .yaml, .yml)")
    table = _table(rows, path)
    positions = table[:, 1:]
    if joint_names is not None:
        positions = _ordered(positions, names, tuple(joint_names), path)
        names = tuple(joint_names)
    return FileTrajectory(table[:, 0], positions, names, str(path))


def _csv_rows(text: str, path) -> tuple[tuple | None, list]:
    rows = [row for row in csv.reader(text.splitlines()) if row and any(cell.strip() for cell in row)]
    if rows and not _is_number(rows[0][0]):
        header = [cell.strip() for cell in rows[0]]
        if header[0].lower() not in ("t", "time"):
            raise TrajectoryError(f"{path}: header {header[0]!r} (allowed: a first column named t or time)")
        return tuple(header[1:]), rows[1:]
    return None, rows


def _yaml_rows(text: str, path) -> tuple[tuple | None, list]:
    import yaml
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise TrajectoryError(f"{path}: not YAML ({' '.join(str(error).split())}) (allowed: a YAML list of rows "
                              f"or {{joints, points}})") from None
    if isinstance(data, dict):
        unknown = set(data) - {"joints", "points"}
        if unknown or "points" not in data:
            raise TrajectoryError(f"{path}: keys {sorted(map(str, data))} (allowed: points, and optionally joints)")
        names = data.get("joints")
        return (None if names is None else tuple(str(n) for n in names)), data["points"]
    if isinstance(data, list):
        return None, data
    raise TrajectoryError(f"{path}: a {type(data).__name__} (allowed: a YAML list of rows or {{joints, points}})")


def _table(rows, path) -> np.ndarray:
    if not rows:
        raise TrajectoryError(f"{path}: no rows (allowed: at least 2 rows of t and positions)")
    for number, row in enumerate(rows, start=1):
        if not isinstance(row, (list, tuple)) or len(row) != len(rows[0]):
            raise TrajectoryError(f"{path}: row {number}: {row!r} (allowed: rows of equal length, t then positions)")
        for cell in row:
            if not _is_number(cell):
                raise TrajectoryError(f"{path}: row {number}: {cell!r} is not a number (allowed: numbers)")
    return np.array([[float(cell) for cell in row] for row in rows], dtype=float)


def _ordered(positions: np.ndarray, names, wanted: tuple, path) -> np.ndarray:
    if names is None:
        if positions.shape[1] != len(wanted):
            raise TrajectoryError(f"{path}: {positions.shape[1]} position columns (allowed: {len(wanted)}, one per "
                                  f"joint: {', '.join(wanted)})")
        return positions
    if len(names) != positions.shape[1]:
        raise TrajectoryError(f"{path}: {len(names)} joint names for {positions.shape[1]} position columns "
                              f"(allowed: one name per column)")
    missing = [n for n in wanted if n not in names]
    if missing:
        raise TrajectoryError(f"{path}: no column for joint {missing[0]!r} (allowed: columns named "
                              f"{', '.join(wanted)})")
    return positions[:, [names.index(n) for n in wanted]]


def _is_number(value) -> bool:
    if isinstance(value, bool):
        return False
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return True
