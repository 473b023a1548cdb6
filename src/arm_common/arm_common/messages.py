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
"""
from __future__ import annotations

import math

import numpy as np
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from arm_common.node_runtime import set_stamp
from arm_common.motor_law import MotorLaw


def joint_state(t_ns: int, names, position=(), velocity=(), effort=()) -> JointState:
    msg = JointState()
    set_stamp(msg.header, t_ns)
    msg.name = list(names)
    msg.position = [float(v) for v in position]
    msg.velocity = [float(v) for v in velocity]
    msg.effort = [float(v) for v in effort]
    return msg


def state_message(t_ns: int, joints, x: np.ndarray, effort=()) -> JointState:
    """A (position, velocity)-per-joint state vector as JointState."""
    return joint_state(t_ns, joints, x[0::2], x[1::2], effort)


def state_vector(msg, joints) -> np.ndarray:
    """The (position, velocity)-per-joint vector of `joints` from a JointState (by name, any order)."""
    index = {n: i for i, n in enumerate(msg.name)}
    x = np.empty(2 * len(joints))
    for k, j in enumerate(joints):
        i = index[j]
        x[2 * k], x[2 * k + 1] = msg.position[i], msg.velocity[i]
    return x


def reference_message(t_ns: int, joints, x_ref, x_rate, effort=()) -> JointTrajectory:
    msg = JointTrajectory()
    set_stamp(msg.header, t_ns)
    msg.joint_names = list(joints)
    point = JointTrajectoryPoint()
    point.positions = [float(v) for v in x_ref[0::2]]
    point.velocities = [float(v) for v in x_ref[1::2]]
    point.accelerations = [float(v) for v in x_rate[1::2]]
    point.effort = [float(v) for v in effort]
    msg.points = [point]
    return msg


def reference_vectors(msg, joints) -> tuple[np.ndarray, np.ndarray]:
    """(x̃, dx̃/dt) from a one-point JointTrajectory; the rate of a position is its velocity."""
    index = {n: i for i, n in enumerate(msg.joint_names)}
    point = msg.points[0]
    x, rate = np.empty(2 * len(joints)), np.empty(2 * len(joints))
    for k, j in enumerate(joints):
        i = index[j]
        x[2 * k], x[2 * k + 1] = point.positions[i], point.velocities[i]
        rate[2 * k], rate[2 * k + 1] = point.velocities[i], point.accelerations[i]
    return x, rate


def currents(msg, motors) -> np.ndarray:
    index = {n: i for i, n in enumerate(msg.name)}
    return np.array([msg.effort[index[m]] for m in motors], dtype=float)


def law_message(t_ns: int, joints, motors, law: MotorLaw) -> JointState:
    names, pos, vel, eff = [], [], [], []
    if law.gain is not None:
        for k, j in enumerate(joints):
            names.append(f"ref/{j}")
            pos.append(law.reference[2 * k])
            vel.append(law.reference[2 * k + 1])
            eff.append(law.reference_rate[2 * k + 1])
        for m, motor in enumerate(motors):
            for k, j in enumerate(joints):
                names.append(f"gain/{motor}/{j}")
                pos.append(law.gain[m, 2 * k])
                vel.append(law.gain[m, 2 * k + 1])
                eff.append(0.0)
    for m, motor in enumerate(motors):
        names.append(f"current/{motor}")
        pos.append(law.current_limit)
        vel.append(0.0)
        eff.append(law.current[m])
    return joint_state(t_ns, names, pos, vel, eff)


def law_from_message(msg, joints, motors) -> MotorLaw:
    """Inverse of `law_message`. Raises KeyError when a labelled entry is missing."""
    index = {n: i for i, n in enumerate(msg.name)}
    current = np.array([msg.effort[index[f"current/{m}"]] for m in motors], dtype=float)
    limit = min((msg.position[index[f"current/{m}"]] for m in motors), default=math.inf)
    if f"ref/{joints[0]}" not in index:
        return MotorLaw(current=current, current_limit=limit)
    n = 2 * len(joints)
    reference, rate = np.empty(n), np.empty(n)
    gain = np.empty((len(motors), n))
    for k, j in enumerate(joints):
        i = index[f"ref/{j}"]
        reference[2 * k], reference[2 * k + 1] = msg.position[i], msg.velocity[i]
        rate[2 * k], rate[2 * k + 1] = msg.velocity[i], msg.effort[i]
        for m, motor in enumerate(motors):
            g = index[f"gain/{motor}/{j}"]
            gain[m, 2 * k], gain[m, 2 * k + 1] = msg.position[g], msg.velocity[g]
    return MotorLaw(current=current, gain=gain, reference=reference, reference_rate=rate,
                    current_limit=limit)
