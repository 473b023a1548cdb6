"""Gravity feedforward ũ of flex2, evaluated at the reference state x̃.

- ``published`` (eq 2.50): ũ1 = p11 g1 + p12 g2, ũ2 = p21 g1 + p22 g2 with P and g of the model variant.
  Kept as printed: it has units of acceleration, not current.
- ``physical``: the motor current that holds x̃ against gravity through the spring at rest,
  k_t ũ = G(x̃) (link static balance τs = G, motor k_t U = τs).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from arm_flex2 import model as fm

FEEDFORWARDS = ("published", "physical", "none")


def feedforward_current(params: fm.Flex2Params, kind: str, x_ref: np.ndarray) -> np.ndarray:
    if kind == "none":
        return np.zeros(2)
    G = fm.gravity(params, x_ref[0], x_ref[2])
    if kind == "published":
        return fm.link_inverse_inertia(params, x_ref[2]) @ G
    if kind == "physical":
        return G / params.k_t
    raise ValueError(f"feedforward must be one of {FEEDFORWARDS}, got {kind!r}")


class LastFeedforward:
    """`feedforward_current` of one model and kind, kept for the last reference it was asked for: a point
    reference asks for the same x̃ at every step. What it returns is read-only, since it is handed out again."""

    def __init__(self, params: fm.Flex2Params, kind: str):
        self._params, self._kind = params, kind
        self._of_bytes = lru_cache(maxsize=1)(self._current)   # keyed on x̃'s doubles

    def __call__(self, x_ref: np.ndarray) -> np.ndarray:
        return self._of_bytes(np.asarray(x_ref, dtype=float).tobytes())

    def _current(self, key: bytes) -> np.ndarray:
        current = feedforward_current(self._params, self._kind, np.frombuffer(key))
        current.setflags(write=False)
        return current
