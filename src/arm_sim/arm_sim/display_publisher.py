"""The sim's 3D view of the run: at every shown step (`display_hz` of simulated time) the arm on /arm/markers
(visualization_msgs/MarkerArray), and, once the reference of that stamp is in, its ghost on /arm/markers and
the tracking error on /arm/tracking_error (sensor_msgs/JointState: per joint, position = x − x̃ and
velocity = ẋ − x̃̇); with the arm, the motor currents of that state on /arm/applied_current (JointState, effort
per motor [A]). Recorded like every run topic; a system without a geometry publishes none of it."""
from __future__ import annotations

import numpy as np
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray   # published as the CDR bytes arm_sim.marker_cdr writes

from arm_common import cdr, messages
from arm_common.node_runtime import RUN_QOS
from arm_sim.display_frames import FramePairing, display_every
from arm_sim.marker_cdr import arm_markers, ghost_markers


class DisplayPublisher:
    def __init__(self, node, figure_of, plant, every: int, ts_ns: int):
        self.figure_of, self.plant, self.every, self.ts_ns = figure_of, plant, every, ts_ns
        self.pairing = FramePairing(plant.joint_names)
        # One scale for the whole run (the arm's reach at its initial state), so the drawing never resizes.
        start = plant.measure(plant.initial_state(), np.zeros(len(plant.motor_names)))[0]
        self.size = max(figure_of(start).reach, 1e-3)
        self.shown: int = -1
        self.marker_pub = node.create_publisher(MarkerArray, "/arm/markers", RUN_QOS)
        self.error_pub = node.create_publisher(JointState, "/arm/tracking_error", RUN_QOS)
        self.current_pub = node.create_publisher(JointState, "/arm/applied_current", RUN_QOS)
        self.read_reference = cdr.trajectory_reader()
        node.create_subscription(JointTrajectory, "/arm/reference", self.on_reference, RUN_QOS, raw=True)

    @classmethod
    def for_sim(cls, node, system, config: dict, plant):
        """The sim's display, or None (display_hz = 0, or a system without a geometry)."""
        every = display_every(config["display_hz"], config["Ts"])
        figure_of = system.figure_function(config) if every is not None else None
        return None if figure_of is None else cls(node, figure_of, plant, every, int(round(config["Ts"] * 1e9)))

    def shows(self, k: int) -> bool:
        return k % self.every == 0

    def on_state(self, k: int, x, current) -> None:
        """After the state of step k is published (again, on a re-send: shown once)."""
        if not self.shows(k) or k <= self.shown:
            return
        self.shown = k
        current = np.zeros(len(self.plant.motor_names)) if current is None else current
        position, velocity, _ = self.plant.measure(x, current)
        stamp = k * self.ts_ns
        self.marker_pub.publish(arm_markers(self.figure_of(position), stamp, self.size))
        self.current_pub.publish(messages.joint_state(stamp, self.plant.motor_names, effort=current))
        self.publish_pair(stamp, self.pairing.state(stamp, position, velocity))

    def on_reference(self, raw: bytes) -> None:
        # Every reference's stamp is read, the reference itself only at a shown step.
        try:
            stamp = cdr.stamp_of(raw)
            if stamp % self.ts_ns or not self.shows(stamp // self.ts_ns):
                return
            ref = self.read_reference(raw)
        except ValueError:
            return   # the subscribers of the run count malformed references; the view only skips one
        self.publish_pair(stamp, self.pairing.reference(stamp, ref.joint_names, ref.positions, ref.velocities))

    def publish_pair(self, stamp: int, pair) -> None:
        if pair is None:
            return
        x_ref, position_error, velocity_error = pair
        self.marker_pub.publish(ghost_markers(self.figure_of(x_ref), stamp, self.size))
        self.error_pub.publish(messages.joint_state(stamp, self.plant.joint_names, position_error, velocity_error))
