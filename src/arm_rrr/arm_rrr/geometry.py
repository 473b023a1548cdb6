"""rrr drawn: the model's joint positions (eqs 7, 8) in the vertical plane (its y, against gravity, drawn as
z), a motor at each joint."""
from __future__ import annotations

import numpy as np

from arm_common.arm_figure import ArmFigure
from arm_rrr.parameters import model_from_config
from arm_rrr.model import joint_positions


def geometry(config: dict):
    params = model_from_config(config)

    def figure_of(positions) -> ArmFigure:
        planar = joint_positions(np.asarray(positions, dtype=float), params)
        chain = np.column_stack([planar[:, 0], np.zeros(len(planar)), planar[:, 1]])
        return ArmFigure(chain, chain[:3])
    return figure_of
