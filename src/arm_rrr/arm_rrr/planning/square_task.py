"""The square task of the rrr source (section 2.5, eqs 36-40): where the end effector goes, and when.

The end effector runs the square 1 (1.5, 1.5) → 2 (1.5, 2.0) → 3 (2.0, 2.0) → 4 (2.0, 1.5) → 1 [m], each side in
T = 0.5 s as a quintic with zero end velocity and acceleration (eq 40):

    p(t) = p0 + Δ (10 s³ − 15 s⁴ + 6 s⁵),  s = t / T,  Δ = p1 − p0.

Only (x, y) is prescribed for the redundant cases. The square cases prescribe the orientation α too, as a
quintic per side through five vertex values (the end of a side starts the next; vertex 1 counts twice,
α_1A ≠ α_1D). The source samples the path every dt = 1 ms over t = 0 … 2 s (2001 samples).
"""
from __future__ import annotations

import numpy as np

SQUARE_VERTICES = ((1.5, 1.5), (1.5, 2.0), (2.0, 2.0), (2.0, 1.5))   # [m], vertices 1-4
SIDE_DURATION = 0.5  # [s] per side (Table 3)
PATH_DURATION = 4 * SIDE_DURATION
DT = 1e-3  # [s] integration step of the source


def quintic(p0, p1, duration: float, t):
    """Rest-to-rest quintic from p0 to p1 over ``duration`` [s] (eq 40), clamped outside [0, duration].

    Returns (p, ṗ, p̈) with p = p0 + Δ (10 s³ − 15 s⁴ + 6 s⁵), s = t / duration, Δ = p1 − p0; broadcasts.
    """
    p0 = np.asarray(p0, dtype=float)
    delta = np.asarray(p1, dtype=float) - p0
    s = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)
    position = p0 + delta * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
    velocity = delta * (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / duration
    acceleration = delta * (60 * s - 180 * s ** 2 + 120 * s ** 3) / duration ** 2
    return position, velocity, acceleration


def _side_index(t):
    """Side (0..3) and local time of each t; t ≤ 0.5 s is side A as in appendix F (ends are at rest anyway)."""
    t = np.clip(np.asarray(t, dtype=float), 0.0, PATH_DURATION)
    side = np.clip(np.ceil(t / SIDE_DURATION - 1e-9).astype(int) - 1, 0, 3)
    return side, t - SIDE_DURATION * side


def square_path(t):
    """Task reference on the square at times t (...,) [s] → (x, ẋ, ẍ), each (..., 2) [m, m/s, m/s²]; held at
    vertex 1 outside [0, 2 s]."""
    vertices = np.asarray(SQUARE_VERTICES + SQUARE_VERTICES[:1], dtype=float)
    side, local_t = _side_index(t)
    return quintic(vertices[side], vertices[side + 1], SIDE_DURATION, local_t[..., None])


def orientation_profile(vertex_alphas, t):
    """Orientation α(t) through five vertex values (..., 5) [rad] at times t (N,) [s], a quintic per side
    → (α, α̇, α̈), each (..., N)."""
    vertex_alphas = np.asarray(vertex_alphas, dtype=float)
    if vertex_alphas.shape[-1] != 5:
        raise ValueError(f"need 5 vertex orientations (vertices 1, 2, 3, 4, 1), got shape {vertex_alphas.shape}")
    side, local_t = _side_index(t)
    return quintic(vertex_alphas[..., side], vertex_alphas[..., side + 1], SIDE_DURATION, local_t)


def time_grid(dt: float = DT, duration: float = PATH_DURATION) -> np.ndarray:
    """Sample times 0, dt, …, duration [s] (2001 samples for the defaults); ValueError unless duration is a
    positive multiple of dt."""
    n = int(round(duration / dt))
    if n < 1 or abs(n * dt - duration) > 1e-9 * max(1.0, duration):
        raise ValueError(f"duration {duration} must be a positive multiple of dt {dt}")
    return np.linspace(0.0, duration, n + 1)
