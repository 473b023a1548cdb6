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
    skipped, first = _first_well_formed(raws, layout_of, on_malformed)
    if first is None:
        return np.zeros(0, dtype=np.int64), [], []
    raws = raws[skipped:]
    stamps = np.empty(len(raws), dtype=np.int64)
    alike, stamps_alike, values_alike = _rows_like(raws, first)
    stamps[alike] = stamps_alike
    others = np.setdiff1d(np.arange(len(raws)), alike)
    names = list(first.names)
    laid_out, malformed = _other_layouts(raws, others, skipped, layout_of, on_malformed, names)
    out = [np.full((len(raws), len(names)), np.nan) for _ in first.arrays]
    for k, values in values_alike.items():
        out[k][alike, :len(first.names)] = values
    column = {n: c for c, n in enumerate(names)}
    for i, lay in laid_out:
        stamps[i] = stamp_of(raws[i])
        cols = [column[n] for n in lay.names]
        for k, (offset, n) in enumerate(lay.arrays):
            if n:
                out[k][i, cols] = np.frombuffer(raws[i], dtype="<f8", count=n, offset=offset)
    keep = np.ones(len(raws), dtype=bool)
    keep[malformed] = False
    return stamps[keep], names, [a[keep] for a in out]


def _first_well_formed(raws: list[bytes], layout_of, on_malformed):
    """(index, layout) of the first well-formed message ((len(raws), None) when there is none); the malformed
    ones before it go to `on_malformed`, or raise without it."""
    for i, raw in enumerate(raws):
        try:
            return i, _layout(i, raw, layout_of)
        except ValueError as err:
            if on_malformed is None:
                raise
            on_malformed(i, str(err))
    return len(raws), None


def _rows_like(raws: list[bytes], first) -> tuple[np.ndarray, np.ndarray, dict[int, np.ndarray]]:
    """(the rows laid out as `first`, their stamps [ns], {array index: (rows, n) values} of its non-empty
    arrays), read as one block: a row is alike when it has the same length and every byte but the stamp and
    the array payloads is the same."""
    rows = np.flatnonzero([len(r) == first.length for r in raws])
    if not len(rows):
        return rows, np.zeros(0, dtype=np.int64), {}
    block = np.frombuffer(b"".join(raws[i] for i in rows), dtype=np.uint8).reshape(len(rows), first.length)
    structural = np.zeros(first.length, dtype=bool)
    for a, b in first.structure():
        structural[a:b] = True
    alike = np.all(block[:, structural] == block[0, structural], axis=1)
    rows, block = rows[alike], block[alike]
    at = first.stamp_offset
    sec = block[:, at:at + 4].copy().view("<i4")[:, 0].astype(np.int64)
    nsec = block[:, at + 4:at + 8].copy().view("<u4")[:, 0].astype(np.int64)
    values = {k: block[:, offset:offset + 8 * n].copy().view("<f8") for k, (offset, n) in enumerate(first.arrays)
              if n}
    return rows, sec * 1_000_000_000 + nsec, values


def _other_layouts(raws, rows, skipped: int, layout_of, on_malformed, names: list[str]):
    """([(row, its layout)] of the other well-formed rows, [the malformed rows]); the names a row adds are
    appended to `names`."""
    laid_out, malformed = [], []
    for i in rows:
        try:
            lay = _layout(int(i) + skipped, raws[i], layout_of)
        except ValueError as err:
            if on_malformed is None:
                raise
            on_malformed(int(i) + skipped, str(err))
            malformed.append(i)
            continue
        for n in lay.names:
            if n not in names:
                names.append(n)
        laid_out.append((i, lay))
    return laid_out, malformed
