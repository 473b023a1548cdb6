"""Standard-message codecs of the stack (all stamped with the simulated time of their step).

- States and plain currents: `sensor_msgs/JointState`.
- References: `trajectory_msgs/JointTrajectory` with one point (positions, velocities, accelerations, and
  `effort` for a planned torque where a system has one). JointState has no acceleration field, and the
  policy law needs the reference's rate.
- The per-step motor law of `policy` mode: one `sensor_msgs/JointState` whose `name` labels every entry
  (so `ros2 topic echo` reads as a table):
    ``ref/<joint>``           position, velocity = reference; effort = its acceleration
    ``gain/<motor>/<joint>``  position = gain on the position error [A/rad], velocity = on the velocity error
    ``current/<motor>``       effort = held current [A]; position = current limit [A] (inf: none)
  The state order is (position, velocity) per joint, as in flex2's x = (θ1, θ̇1, θ2, θ̇2, …).

Messages travel as their CDR bytes (`arm_common.cdr`): builders return bytes to publish, readers take the
decoded `JointStateData` / `TrajectoryData` of a raw subscription. Name lookups are cached per name order.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from arm_common import cdr
from arm_common.cdr import JointStateData, TrajectoryData
from arm_common.motor_law import MotorLaw


def joint_state(t_ns: int, names, position=(), velocity=(), effort=()) -> bytes:
    return cdr.encode_joint_state(t_ns, names, position, velocity, effort)


def state_message(t_ns: int, joints, x: np.ndarray, effort=()) -> bytes:
    """A (position, velocity)-per-joint state vector as JointState."""
    return joint_state(t_ns, joints, x[0::2], x[1::2], effort)


@lru_cache(maxsize=256)
def _rows(names: tuple[str, ...], wanted: tuple[str, ...]) -> np.ndarray:
    """Where each of `wanted` sits in `names` (KeyError naming the first one missing)."""
    index = {n: i for i, n in enumerate(names)}
    rows = np.array([index[w] for w in wanted], dtype=np.intp)
    rows.setflags(write=False)   # shared by every caller through the cache
    return rows


def state_vector(msg: JointStateData, joints) -> np.ndarray:
    """The (position, velocity)-per-joint vector of `joints` from a JointState (by name, any order)."""
    rows = _rows(msg.name, tuple(joints))
    x = np.empty(2 * len(rows))
    x[0::2], x[1::2] = msg.position[rows], msg.velocity[rows]
    return x


def reference_message(t_ns: int, joints, x_ref, x_rate, effort=()) -> bytes:
    x_ref, x_rate = np.asarray(x_ref, dtype=float), np.asarray(x_rate, dtype=float)
    return cdr.encode_trajectory(t_ns, joints, x_ref[0::2], x_ref[1::2], x_rate[1::2], effort)


def reference_vectors(msg: TrajectoryData, joints) -> tuple[np.ndarray, np.ndarray]:
    """(x̃, dx̃/dt) from a one-point JointTrajectory; the rate of a position is its velocity."""
    rows = _rows(msg.joint_names, tuple(joints))
    x, rate = np.empty(2 * len(rows)), np.empty(2 * len(rows))
    x[0::2], x[1::2] = msg.positions[rows], msg.velocities[rows]
    rate[0::2], rate[1::2] = x[1::2], msg.accelerations[rows]
    return x, rate


def currents(msg: JointStateData, motors) -> np.ndarray:
    return msg.effort[_rows(msg.name, tuple(motors))]


@lru_cache(maxsize=32)
def _law_names(joints: tuple[str, ...], motors: tuple[str, ...], with_gain: bool) -> tuple[str, ...]:
    names = ([f"ref/{j}" for j in joints] + [f"gain/{m}/{j}" for m in motors for j in joints]) if with_gain else []
    return tuple(names + [f"current/{m}" for m in motors])


class _LawWriter:
    """One law layout's message, built by a single gather from the law's arrays joined end to end.

    The joined source is (reference, gain row by row, reference_rate, current, limit, 0) with the gain, or
    (current, limit, 0) without; `_index` picks the message's position, velocity and effort from it."""

    def __init__(self, joints: tuple, motors: tuple, with_gain: bool, flags: tuple):
        nj, nm, nf, n = len(joints), len(motors), len(flags), 2 * len(joints)
        names = _law_names(joints, motors, with_gain) + flags
        if with_gain:
            gain, rate, cur = n, n + nm * n, 2 * n + nm * n
            limit, zero = cur + nm, cur + nm + 1
            pos_gain = [gain + m * n + 2 * j for m in range(nm) for j in range(nj)]
            position = [2 * j for j in range(nj)] + pos_gain + [limit] * nm
            velocity = [2 * j + 1 for j in range(nj)] + [i + 1 for i in pos_gain] + [zero] * nm
            effort = [rate + 2 * j + 1 for j in range(nj)] + [zero] * (nm * nj) + [cur + m for m in range(nm)]
        else:
            limit, zero = nm, nm + 1
            position, velocity, effort = [limit] * nm, [zero] * nm, list(range(nm))
        tail = [zero] * nf
        self._index = np.array(position + tail + velocity + tail + effort + tail, dtype=np.intp)
        self._with_gain = with_gain
        self._write = cdr.JointStateWriter(names, (len(names),) * 3)

    def __call__(self, t_ns: int, law: MotorLaw) -> bytes:
        # Without concatenate's dtype keyword (its parsing costs as much as the join): float64 all the same.
        if self._with_gain:
            source = np.concatenate((law.reference, law.gain.ravel(), law.reference_rate, law.current,
                                     (law.current_limit, 0.0)))
        else:
            source = np.concatenate((law.current, (law.current_limit, 0.0)))
        return self._write(t_ns, source[self._index])


@lru_cache(maxsize=32)
def _law_writer(joints: tuple, motors: tuple, with_gain: bool, flags: tuple) -> _LawWriter:
    return _LawWriter(joints, motors, with_gain, flags)


def law_message(t_ns: int, joints, motors, law: MotorLaw, flags=()) -> bytes:
    """The labelled law; `flags` are extra names with zero entries (the driver's ``watchdog/<node>``)."""
    return _law_writer(tuple(joints), tuple(motors), law.gain is not None, tuple(flags))(t_ns, law)


class _LawReader:
    """One received name order's law, read by a single gather from the message's three arrays joined.

    The gather gives (reference, reference_rate, gain row by row, current, the per-motor limits)."""

    def __init__(self, names: tuple, joints: tuple, motors: tuple):
        nj, nm, n = len(joints), len(motors), 2 * len(joints)
        self._size = len(names)
        cur = _rows(names, tuple(f"current/{m}" for m in motors))
        self._with_gain = f"ref/{joints[0]}" in names
        velocity, effort = self._size, 2 * self._size
        parts = []
        if self._with_gain:
            ref = _rows(names, tuple(f"ref/{j}" for j in joints))
            gains = _rows(names, tuple(f"gain/{m}/{j}" for m in motors for j in joints))
            parts += [np.column_stack((ref, velocity + ref)), np.column_stack((velocity + ref, effort + ref)),
                      np.column_stack((gains, velocity + gains))]
        parts += [effort + cur, cur]
        self._index = np.concatenate([p.ravel() for p in parts]).astype(np.intp)
        self._cuts = (n, 2 * n, 2 * n + nm * n) if self._with_gain else (0, 0, 0)
        self._nm, self._n = nm, n

    def __call__(self, msg: JointStateData) -> MotorLaw:
        if not len(msg.position) == len(msg.velocity) == len(msg.effort) == self._size:
            field = next(f for f in ("position", "velocity", "effort") if len(getattr(msg, f)) != self._size)
            raise IndexError(f"{field} has {len(getattr(msg, field))} entries for {self._size} names")
        values = np.concatenate((msg.position, msg.velocity, msg.effort))[self._index]
        a, b, c = self._cuts
        current, limits = values[c:c + self._nm], values[c + self._nm:]
        limit = float(np.minimum.reduce(limits)) if self._nm else np.inf   # a NaN limit stays NaN
        if not self._with_gain:
            return MotorLaw(current=current, current_limit=limit)
        return MotorLaw(current=current, gain=values[b:c].reshape(self._nm, self._n), reference=values[:a],
                        reference_rate=values[a:b], current_limit=limit)


@lru_cache(maxsize=64)
def _law_reader(names: tuple, joints: tuple, motors: tuple) -> _LawReader:
    return _LawReader(names, joints, motors)


def law_from_message(msg: JointStateData, joints, motors) -> MotorLaw:
    """Inverse of `law_message`. Raises KeyError when a labelled entry is missing, IndexError when an array
    does not have one entry per name."""
    return _law_reader(msg.name, tuple(joints), tuple(motors))(msg)
