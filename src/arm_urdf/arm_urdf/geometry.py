"""An arm from a URDF drawn (arm_common.arm_figure) from the forward kinematics of the /joint_states positions:
its links' ``<visual>`` solids at their links' poses (arm_urdf.visual_shapes), a motor at every driven joint,
and the chain through its moving joints' origins to the end of the chain and on to that last link's centre of
mass (a link's frame sits at its joint, so the last one would otherwise not show).

The chain's segment from one point to the next lies in the rigid body of the link at its start (a link and the
links fixed to it, which Pinocchio merges into one body): it is drawn as a stick only when no link of that body
has a visual, so that an arm with shapes shows them, and one without shows its sticks.
"""
from __future__ import annotations

import numpy as np

from arm_common.arm_figure import ArmFigure
from arm_urdf.configured_arm import arm_from_config, last_link
from arm_urdf.visual_shapes import LinkVisuals


def body_of(description, link: str) -> str:
    """The link at the top of `link`'s rigid body: up its parents while the joint above is fixed."""
    while True:
        above = next((j for j in description.joints if j.child == link), None)
        if above is None or above.moving:
            return link
        link = above.parent


def stick_segments(description, owners) -> tuple[int, ...]:
    """The segments i (whose start is on the link owners[i]) of a body without any visual."""
    dressed = {body_of(description, link.name) for link in description.links if link.visuals}
    return tuple(i for i, link in enumerate(owners) if body_of(description, link) not in dressed)


def geometry(config: dict):
    arm = arm_from_config(config)
    description = arm.description
    owners = [description.moving_joints[0].parent] + list(dict.fromkeys([j.child for j in description.moving_joints] + [last_link(description)]))
    motor_links = [description.joint(arm.joint_names[j]).child for j in arm.motor_joint]
    end = owners[-1]
    inertial = next(link.inertial for link in description.links if link.name == end)
    end_offset = np.array(inertial.origin.xyz if inertial is not None else (0.0, 0.0, 0.0), dtype=float)
    visuals = {link.name: LinkVisuals(link.visuals) for link in description.links if link.visuals}
    sticks = stick_segments(description, owners) if visuals else None
    n = arm.link_count

    def figure_of(positions) -> ArmFigure:
        placements = arm.link_placements(np.asarray(positions, dtype=float)[:n])
        chain = [placements[name][1] for name in owners]
        rotation, origin = placements[end]
        chain.append(origin + rotation @ end_offset)
        shapes = tuple(s for name, v in visuals.items() if name in placements for s in v.shapes(*placements[name]))
        return ArmFigure(np.array(chain), [placements[name][1] for name in motor_links], shapes=shapes, sticks=sticks)
    return figure_of
