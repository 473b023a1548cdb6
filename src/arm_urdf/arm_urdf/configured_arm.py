"""The `UrdfArm` of a node's parameters, built once per process and configuration: the sim, the controller,
the reference and the feedforward of a composed container share it, as they share the file it comes from."""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from arm_urdf import builtin
from arm_urdf.model import UrdfArm


def options(config: dict) -> tuple:
    """What of a node's parameters shapes the model, hashable: (urdf, default reduction, gravity, payload)."""
    gravity = config.get("gravity")
    if gravity is None:   # a hand-written arm's sim given a URDF: its own g, pointing down
        gravity = [0.0, 0.0, -float(config.get("g", 9.81))]
    return (str(config["urdf"]), float(config.get("default_reduction", 0.0)), tuple(float(v) for v in gravity),
            float(config.get("payload_mass", 0.0)), str(config.get("payload_link", "")),
            tuple(float(v) for v in config.get("payload_xyz", (0.0, 0.0, 0.0))))


def arm_from_config(config: dict) -> UrdfArm:
    return _arm(*options(config))


@lru_cache(maxsize=8)
def _arm(urdf: str, reduction: float, gravity: tuple, payload_mass: float, payload_link: str,
         payload_xyz: tuple) -> UrdfArm:
    description = builtin.description(urdf)
    if payload_mass > 0.0:
        description = description.with_payload(payload_link or last_link(description), payload_mass, payload_xyz)
    return UrdfArm(description, gravity=np.array(gravity), default_reduction=reduction or None)


def last_link(description) -> str:
    """The link at the end of the chain: the child of the last moving joint, followed down the fixed joints
    while they do not branch (a hand, not one of its fingers)."""
    link = description.moving_joints[-1].child
    while True:
        below = [j.child for j in description.joints if j.parent == link]
        if len(below) != 1:
            return link
        link = below[0]
