"""rpp drawn: a column turning by θ1 about z, a carriage at height d2 on it, a radial arm of extension d3
(docs/rpp.md); the revolute motor at the base, the prismatic drives at the carriage."""
from __future__ import annotations

import numpy as np

from arm_common.arm_figure import ArmFigure

BASE_HEIGHT = 1.0   # [m]: the carriage's d2 = 0, so that a small or negative d2 stays above the floor


def geometry(config: dict):
    def figure_of(positions) -> ArmFigure:
        # The joints come first; the LQR design models add auxiliary states after them (not drawn).
        theta1, d2, d3 = (float(v) for v in list(positions)[:3])
        carriage = np.array([0.0, 0.0, BASE_HEIGHT + d2])
        tip = carriage + d3 * np.array([np.cos(theta1), np.sin(theta1), 0.0])
        chain = np.vstack([np.zeros(3), carriage, tip])
        return ArmFigure(chain, chain[:2])
    return figure_of
