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


def law_message(t_ns: int, joints, motors, law: MotorLaw, flags=()) -> bytes:
    """The labelled law; `flags` are extra names with zero entries (the driver's ``watchdog/<node>``)."""
    joints, motors, flags = tuple(joints), tuple(motors), tuple(flags)
    current = np.asarray(law.current, dtype=float)
    limit, zeros, tail = np.full(len(motors), law.current_limit), np.zeros(len(motors)), np.zeros(len(flags))
    names = _law_names(joints, motors, law.gain is not None) + flags
    if law.gain is None:
        return joint_state(t_ns, names, np.concatenate([limit, tail]), np.concatenate([zeros, tail]),
                           np.concatenate([current, tail]))
    gain = np.asarray(law.gain, dtype=float)
    position = np.concatenate([law.reference[0::2], gain[:, 0::2].ravel(), limit, tail])
    velocity = np.concatenate([law.reference[1::2], gain[:, 1::2].ravel(), zeros, tail])
    effort = np.concatenate([law.reference_rate[1::2], np.zeros(gain[:, 0::2].size), current, tail])
    return joint_state(t_ns, names, position, velocity, effort)


def law_from_message(msg: JointStateData, joints, motors) -> MotorLaw:
    """Inverse of `law_message`. Raises KeyError when a labelled entry is missing."""
    joints, motors = tuple(joints), tuple(motors)
    cur = _rows(msg.name, tuple(f"current/{m}" for m in motors))
    current = msg.effort[cur]
    limit = float(np.min(msg.position[cur])) if len(cur) else np.inf
    if f"ref/{joints[0]}" not in msg.name:
        return MotorLaw(current=current, current_limit=limit)
    ref = _rows(msg.name, tuple(f"ref/{j}" for j in joints))
    gains = _rows(msg.name, tuple(f"gain/{m}/{j}" for m in motors for j in joints)).reshape(len(motors), len(joints))
    n = 2 * len(joints)
    reference, rate = np.empty(n), np.empty(n)
    reference[0::2], reference[1::2] = msg.position[ref], msg.velocity[ref]
    rate[0::2], rate[1::2] = msg.velocity[ref], msg.effort[ref]
    gain = np.empty((len(motors), n))
    gain[:, 0::2], gain[:, 1::2] = msg.position[gains], msg.velocity[gains]
    return MotorLaw(current=current, gain=gain, reference=reference, reference_rate=rate, current_limit=limit)
