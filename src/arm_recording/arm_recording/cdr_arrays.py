"""JointState and one-point JointTrajectory time series straight from raw CDR, without per-message objects.

A 20 s run holds ~40 000 of these messages; decoding each into Python objects takes seconds. Their layout
repeats (same joint names, same array lengths), so the first message gives the byte offsets of every field
and the whole series is read as one numpy array. Messages whose layout differs are parsed one by one.

The CDR layouts are `arm_common.cdr`'s, the ones the nodes write.
"""
from __future__ import annotations

import numpy as np

from arm_common.cdr import joint_state_layout, trajectory_layout  # noqa: F401  (the layouts `series` takes)
from arm_common.cdr import stamp_of


def first_of_each_stamp(stamps: np.ndarray) -> np.ndarray:
    """Rows of the first message of each stamp, in stamp order (a re-sent message is a copy)."""
    return np.unique(stamps, return_index=True)[1]


def series(raws: list[bytes], layout_of) -> tuple[np.ndarray, list[str], list[np.ndarray]]:
    """(stamps_ns, names, [one (n, count) array per double sequence]) of messages with a shared layout.

    Messages whose layout differs from the first are parsed on their own; a name order that differs is an
    error (the stack never changes it within a topic).
    """
    if not raws:
        return np.zeros(0, dtype=np.int64), [], []
    first = layout_of(raws[0])
    same = [len(r) == first.length for r in raws]
    out = [np.full((len(raws), n), np.nan) for _, n in first.arrays]
    stamps = np.empty(len(raws), dtype=np.int64)
    idx = np.flatnonzero(same)
    if len(idx):
        block = np.frombuffer(b"".join(raws[i] for i in idx), dtype=np.uint8).reshape(len(idx), first.length)
        # Same length is not same layout: every byte but the stamp and the array payloads must match.
        structural = np.zeros(first.length, dtype=bool)
        for a, b in first.structure():
            structural[a:b] = True
        alike = np.all(block[:, structural] == block[0, structural], axis=1)
        for i in idx[~alike]:
            same[i] = False
        idx, block = idx[alike], block[alike]
        sec = block[:, first.stamp_offset:first.stamp_offset + 4].copy().view("<i4")[:, 0].astype(np.int64)
        nsec = block[:, first.stamp_offset + 4:first.stamp_offset + 8].copy().view("<u4")[:, 0].astype(np.int64)
        stamps[idx] = sec * 1_000_000_000 + nsec
        for k, (offset, n) in enumerate(first.arrays):
            if n:
                out[k][idx] = block[:, offset:offset + 8 * n].copy().view("<f8")
    for i in np.flatnonzero(~np.asarray(same)):
        lay = layout_of(raws[i])
        if lay.names != first.names:
            raise ValueError(f"message {i} changes the joint names: {lay.names} vs {first.names}")
        stamps[i] = stamp_of(raws[i])
        for k, (offset, n) in enumerate(lay.arrays):
            if n:
                out[k][i] = np.frombuffer(raws[i], dtype="<f8", count=n, offset=offset)
    return stamps, list(first.names), out
