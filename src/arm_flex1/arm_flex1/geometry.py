"""flex1 drawn: one link hanging from its joint (θ = 0 down: the gravity torque is M g L sin θ), of length
2L (L is the distance to its centre of mass), and the motor with a mark at its rotor angle."""
from __future__ import annotations

import numpy as np

from arm_common.arm_figure import ArmFigure
from arm_flex1.model import Flex1Params


def _down(length: float, angle: float) -> np.ndarray:
    return length * np.array([np.sin(angle), 0.0, -np.cos(angle)])


def geometry(config: dict):
    length = 2 * Flex1Params.from_config(config).L

    def figure_of(positions) -> ArmFigure:
        link, motor = (float(v) for v in positions)
        return ArmFigure(np.vstack([np.zeros(3), _down(length, link)]), np.zeros((1, 3)),
                         _down(0.25 * length, motor)[None, :])
    return figure_of
