"""What an arm looks like at one instant, as plain points and solids: a system's geometry function returns it,
the sim's 3D markers (`arm_sim.marker_cdr`) and the report's animation draw it.

A system that provides a geometry (the System field `geometry`) gives a function `config -> figure_of`, where
`figure_of(positions)` maps the /joint_states positions (in the plant's joint order) to an ArmFigure. The world
frame has z up; units are metres.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Shape:
    """One solid of the arm, placed in the world frame (a URDF visual at its link's pose).

    kind: "box", "cylinder", "sphere" or "mesh"; position [m] of its centre (a mesh: of its own origin); orientation: the unit
    quaternion (x, y, z, w) of its frame; scale: a box's edges [m], a cylinder's diameter, diameter and length
    along its z [m], a sphere's diameter three times [m], a mesh's scale factors (1: the file's own size);
    color: rgba in [0, 1], or None where the file gives none; mesh: the mesh file's URI (file://...), else ""."""
    kind: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    scale: tuple[float, float, float]
    color: tuple[float, float, float, float] | None = None
    mesh: str = ""


@dataclass(frozen=True)
class ArmFigure:
    """chain: (n, 3) points from the base to the tip, drawn as one polyline (the links);
    motors: (m, 3) motor centres; rotor_marks: (m, 3) end points of a short line from each motor centre along
    its rotor angle (flexible joints: the mark and the link part when the spring twists), or None;
    shapes: the arm's own solids (a URDF's visuals); sticks: with shapes, the segments i (chain[i] to
    chain[i + 1]) still drawn as lines, those of links without a solid; None: the whole chain."""
    chain: np.ndarray
    motors: np.ndarray
    rotor_marks: np.ndarray | None = None
    shapes: tuple[Shape, ...] = ()
    sticks: tuple[int, ...] | None = None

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
