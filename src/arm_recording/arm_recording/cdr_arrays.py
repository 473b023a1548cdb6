"""JointState and one-point JointTrajectory time series straight from raw CDR, without per-message objects.

A 20 s run holds ~40 000 of these messages; decoding each into Python objects takes seconds. Their layout
repeats (same joint names, same array lengths), so the first message gives the byte offsets of every field
and the whole series is read as one numpy array. Messages whose layout differs are parsed one by one; one
whose names differ (a command the driver's watchdog flagged carries extra labelled entries) adds its new
names as columns, NaN in the rows of the messages that lack them. A message whose bytes are not its topic's
CDR (cut short, or damaged) is an error, or, when the caller asks, reported and left out.

The CDR layouts are `arm_common.cdr`'s, the ones the nodes write.
"""
from __future__ import annotations

import numpy as np

from arm_common.cdr import joint_state_layout, trajectory_layout  # noqa: F401  (the layouts `series` takes)
from arm_common.cdr import checked_layout, stamp_of


def first_of_each_stamp(stamps: np.ndarray) -> np.ndarray:
    """Rows of the first message of each stamp, in stamp order (a re-sent message is a copy)."""
    return np.unique(stamps, return_index=True)[1]


STAMPED_MIN_BYTES = 12     # the encapsulation header and a builtin_interfaces/Time


def clock_stamps(raws: list[bytes]) -> np.ndarray:
    """The stamps [ns] of rosgraph_msgs/Clock messages (or of any message that starts with a Header)."""
    return np.array([stamp_of(r) for r in raws], dtype=np.int64)


def _check_counts(i: int, layout, width: int) -> None:
    for _, n in layout.arrays:
        if n not in (0, width):
            raise ValueError(f"message {i}: an array of {n} values for {width} names")


def _layout(i: int, raw: bytes, layout_of):
    """The layout of message i; ValueError (naming it) when its bytes are not that message."""
    try:
        layout = checked_layout(layout_of, raw)
    except ValueError as err:
        raise ValueError(f"message {i}: {err}") from None
    _check_counts(i, layout, len(layout.names))
    return layout


def series(raws: list[bytes], layout_of, on_malformed=None) -> tuple[np.ndarray, list[str], list[np.ndarray]]:
    """(stamps_ns, names, [one (n, len(names)) array per double sequence]) of one topic's messages.

    Column c of every array belongs to names[c]: the first message's names, then the names other messages
    add, in the order they appear. An empty sequence, or a name a message lacks, is NaN.
    A message whose bytes are not the topic's CDR raises ValueError; with `on_malformed(i, reason)` it is
    reported there and left out instead, as a node drops it on arrival (so the rows are the well-formed ones).
    """
    first, skipped = None, 0     # the first well-formed message gives the layout of the fast path
    for skipped, raw in enumerate(raws):
        try:
            first = _layout(skipped, raw, layout_of)
            break
        except ValueError as err:
            if on_malformed is None:
                raise
            on_malformed(skipped, str(err))
    if first is None:
        return np.zeros(0, dtype=np.int64), [], []
    raws = raws[skipped:]
    names = list(first.names)
    width = len(names)
    same = np.array([len(r) == first.length for r in raws])
    keep = np.ones(len(raws), dtype=bool)
    stamps = np.empty(len(raws), dtype=np.int64)
    fast: list[tuple[int, np.ndarray]] = []    # (array index, values of the rows in `idx`)
    idx = np.flatnonzero(same)
    if len(idx):
        block = np.frombuffer(b"".join(raws[i] for i in idx), dtype=np.uint8).reshape(len(idx), first.length)
        # Same length is not same layout: every byte but the stamp and the array payloads must match.
        structural = np.zeros(first.length, dtype=bool)
        for a, b in first.structure():
            structural[a:b] = True
        alike = np.all(block[:, structural] == block[0, structural], axis=1)
        same[idx[~alike]] = False
        idx, block = idx[alike], block[alike]
        sec = block[:, first.stamp_offset:first.stamp_offset + 4].copy().view("<i4")[:, 0].astype(np.int64)
        nsec = block[:, first.stamp_offset + 4:first.stamp_offset + 8].copy().view("<u4")[:, 0].astype(np.int64)
        stamps[idx] = sec * 1_000_000_000 + nsec
        fast = [(k, block[:, offset:offset + 8 * n].copy().view("<f8"))
                for k, (offset, n) in enumerate(first.arrays) if n]
    slow = []
    column = {n: c for c, n in enumerate(names)}
    for i in np.flatnonzero(~same):
        try:
            lay = _layout(int(i) + skipped, raws[i], layout_of)
        except ValueError as err:
            if on_malformed is None:
                raise
            on_malformed(int(i) + skipped, str(err))
            keep[i] = False
            continue
        for n in lay.names:
            if n not in column:
                column[n] = len(names)
                names.append(n)
        slow.append((i, lay))
    out = [np.full((len(raws), len(names)), np.nan) for _ in first.arrays]
    for k, values in fast:
        out[k][idx, :width] = values
    for i, lay in slow:
        stamps[i] = stamp_of(raws[i])
        cols = [column[n] for n in lay.names]
        for k, (offset, n) in enumerate(lay.arrays):
            if n:
                out[k][i, cols] = np.frombuffer(raws[i], dtype="<f8", count=n, offset=offset)
    return stamps[keep], names, [a[keep] for a in out]
