"""What an arm looks like at one instant, as plain points: a system's geometry function returns it, the sim's
marker publisher (`arm_sim.display`) and the report's animation draw it.

A system that provides a geometry (the System field `geometry`) gives a function `config -> figure_of`, where
`figure_of(positions)` maps the /joint_states positions (in the plant's joint order) to an ArmFigure. The world
frame has z up; units are metres.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ArmFigure:
    """chain: (n, 3) points from the base to the tip, drawn as one polyline (the links);
    motors: (m, 3) motor centres; rotor_marks: (m, 3) end points of a short line from each motor centre along
    its rotor angle (flexible joints: the mark and the link part when the spring twists), or None."""
    chain: np.ndarray
    motors: np.ndarray
    rotor_marks: np.ndarray | None = None

    def __post_init__(self):
        for name in ("chain", "motors", "rotor_marks"):
            value = getattr(self, name)
            if value is not None:
                array = np.asarray(value, dtype=float).reshape(-1, 3)
                object.__setattr__(self, name, array)

    @property
    def reach(self) -> float:
        """The largest distance of any point from the origin (sizes a view of the arm)."""
        points = [self.chain, self.motors] + ([self.rotor_marks] if self.rotor_marks is not None else [])
        return float(max(np.max(np.linalg.norm(p, axis=1)) for p in points if len(p)))


def planar_chain(lengths, absolute_angles, up: bool = False) -> np.ndarray:
    """Points of a planar chain in the vertical x-z plane: link i of `lengths[i]` at absolute angle φ_i, measured
    from the x axis towards z (up=False) or from the z axis towards x (up=True: θ = 0 is upright)."""
    phi = np.asarray(absolute_angles, dtype=float)
    lengths = np.asarray(lengths, dtype=float)
    along, across = (np.sin(phi), np.cos(phi)) if up else (np.cos(phi), np.sin(phi))
    steps = np.stack([lengths * along, np.zeros_like(phi), lengths * across], axis=-1)
    return np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])
