"""flex2 drawn: two links in the vertical plane, θ measured from the upright (V = m g L cos θ, eq 2.40), θ2
relative to link 1; motor 1 at the base, motor 2 at the elbow, each with a mark at its rotor angle (θM1
absolute, θM2 relative to link 1, as the links), so the springs' twist shows."""
from __future__ import annotations

import numpy as np

from arm_common.arm_figure import ArmFigure, planar_chain
from arm_flex2.model import Flex2Params

ROTOR_MARK = 0.25   # the rotor mark's length, a fraction of L1


def geometry(config: dict):
    p = Flex2Params.from_config(config)

    def figure_of(positions) -> ArmFigure:
        theta1, theta2, motor1, motor2 = (float(v) for v in positions)
        chain = planar_chain((p.L1, p.L2), (theta1, theta1 + theta2), up=True)
        mark = planar_chain((ROTOR_MARK * p.L1,), (motor1,), up=True)[1]
        mark2 = chain[1] + planar_chain((ROTOR_MARK * p.L1,), (theta1 + motor2,), up=True)[1]
        return ArmFigure(chain, chain[:2], np.vstack([mark, mark2]))
    return figure_of
