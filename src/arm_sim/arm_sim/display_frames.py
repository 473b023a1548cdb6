"""The arm shown in 3D, without ROS: which steps are shown, and the frames' pairing with the reference.

A frame is due every `display_every` steps (display_hz of simulated time). The arm is drawn from the state
at once; its reference ghost and the tracking error e = x − x̃ need the reference of the same stamp, which
may arrive before or after the state (a reference sent ahead, or one answering /clock): the frame's state
waits for it here, paired by stamp as the analysis pairs them, never by arrival.
"""
from __future__ import annotations

import numpy as np

MAX_PENDING = 64   # frames whose reference has not come (a run without a reference must not grow this)


def display_every(display_hz: float, Ts: float) -> int | None:
    """Steps between two frames (at least 1), or None when display_hz is 0 (no display)."""
    if display_hz <= 0.0:
        return None
    return max(1, int(round(1.0 / (display_hz * Ts))))


class FramePairing:
    """The states of shown steps, waiting for their reference; `reference` returns the pair once both exist."""

    def __init__(self, joint_names):
        self.joint_names = tuple(joint_names)
        self.states: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.references: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.paired: set[int] = set()

    def _take(self, stamp_ns: int):
        if stamp_ns in self.paired or stamp_ns not in self.states or stamp_ns not in self.references:
            return None
        self.paired.add(stamp_ns)
        (x, v), (x_ref, v_ref) = self.states.pop(stamp_ns), self.references.pop(stamp_ns)
        return x_ref, x - x_ref, v - v_ref

    def state(self, stamp_ns: int, positions, velocities):
        """A shown step's state; (reference positions, position error, velocity error) if its reference is in."""
        self.states[stamp_ns] = (np.asarray(positions, dtype=float), np.asarray(velocities, dtype=float))
        _trim(self.states)
        return self._take(stamp_ns)

    def reference(self, stamp_ns: int, names, positions, velocities):
        """A reference of a shown step (the caller filters by stamp); the pair as `state` gives it, or None.
        The reference's joints are matched by name; one that lacks a joint of the state pairs with nothing."""
        index = {n: i for i, n in enumerate(names)}
        if any(n not in index for n in self.joint_names) or len(velocities) < len(names):
            return None
        order = [index[n] for n in self.joint_names]
        self.references[stamp_ns] = (np.asarray(positions, dtype=float)[order],
                                     np.asarray(velocities, dtype=float)[order])
        _trim(self.references)
        return self._take(stamp_ns)


def _trim(pending: dict) -> None:
    while len(pending) > MAX_PENDING:
        pending.pop(min(pending))
