"""What a recording holds, in one pass and bounded memory: `arm info BAG` (`text`), and the metadata.yaml
`arm reindex` writes.

For each file: its messages' count and first and last log times, its size, whether it is complete. For each topic:
its type, QoS, type hash, count, first and last log times, and the rate (count − 1) / (last − first) [Hz, per
second of recording]. For the run: the first and last header stamps of /joint_states (the simulated time
span), and its description, as `arm_analysis.load` reads it (the ``arm_run`` metadata record, then what the
nodes published on /arm/run_description). Read through `BagStream`, one file at a time, so a split bag's
counts are per file and the memory is one chunk's.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

from arm_common import run_description, strict_json
from arm_common.cdr import stamp_of
from arm_common.errors import RecordingUnreadable
from arm_recording.bag_stream import BagStream, RecordedTopic
from arm_recording.readable_part import scan_mcap

STATES = "/joint_states"
STAMPED_MIN_BYTES = 12     # the encapsulation header and a builtin_interfaces/Time
RUN_RECORD = "arm_run"


@dataclass
class Span:
    """Messages counted, and their first and last log times [ns] (None before the first)."""

    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None

    def add(self, log_time_ns: int) -> None:
        self.count += 1
        self.first_ns = log_time_ns if self.first_ns is None else min(self.first_ns, log_time_ns)
        self.last_ns = log_time_ns if self.last_ns is None else max(self.last_ns, log_time_ns)

    @property
    def duration_s(self) -> float:
        return (self.last_ns - self.first_ns) / 1e9 if self.count else 0.0

    @property
    def rate_hz(self) -> float:
        """(count − 1) / (last − first) [Hz]; 0 with fewer than two messages or no time between them."""
        return (self.count - 1) / self.duration_s if self.count > 1 and self.duration_s > 0 else 0.0


@dataclass
class FileSummary:
    path: Path
    size: int
    complete: bool
    span: Span = field(default_factory=Span)


@dataclass
class BagSummary:
    path: Path
    storage: str
    files: list[FileSummary] = field(default_factory=list)
    topics: dict[str, RecordedTopic] = field(default_factory=dict)
    spans: dict[str, Span] = field(default_factory=dict)        # per topic
    hashes: dict[str, str] = field(default_factory=dict)        # topic -> its channel's topic_type_hash
    whole: Span = field(default_factory=Span)
    sim_span_ns: tuple[int, int] | None = None                  # first and last /joint_states stamps
    run_info: dict = field(default_factory=dict)
    truncation_reason: str = ""

    @property
    def size(self) -> int:
        return sum(f.size for f in self.files)


def cdr_string(data: bytes) -> str:
    """The text of a std_msgs/String's CDR bytes: the encapsulation header, a u32 length counting the NUL, then
    the UTF-8 text and its NUL."""
    little = data[1] == 1 if len(data) > 1 else True
    (length,) = struct.unpack_from("<I" if little else ">I", data, 4)
    return data[8:8 + max(length - 1, 0)].decode("utf-8")


def summarize(path: Path | str) -> BagSummary:
    """The summary of the recording at `path` (module docstring)."""
    path = Path(path)
    whole = BagStream(path)
    out = BagSummary(path, "sqlite3" if whole.sqlite else "mcap")
    descriptions: list[str] = []
    if whole.sqlite:   # rosbags reads every .db3 of the folder in one stream: the counts go to the first
        for file in whole.files:
            out.files.append(FileSummary(file, file.stat().st_size, True))
        _read(out, whole, out.files[0], descriptions)
    else:
        for file in whole.files:
            out.files.append(FileSummary(file, file.stat().st_size, _complete(file)))
            _read(out, BagStream(file), out.files[-1], descriptions)
    try:
        out.run_info.update(run_description.run_info(descriptions))
    except run_description.DamagedDescription as err:
        raise RecordingUnreadable(f"{path}: {run_description.TOPIC} {err}: the recording is damaged") from None
    return out


def _read(out: BagSummary, stream: BagStream, file: FileSummary, descriptions: list[str]) -> None:
    """One stream's messages counted into `out` and `file`; its topics, records and run description kept."""
    for log_time, topic, data in stream:
        file.span.add(log_time)
        out.whole.add(log_time)
        out.spans.setdefault(topic, Span()).add(log_time)
        if topic == run_description.TOPIC:
            descriptions.append(_text(data, out.path))
        elif topic == STATES and len(data) >= STAMPED_MIN_BYTES:
            stamp = stamp_of(data)
            first, last = out.sim_span_ns or (stamp, stamp)
            out.sim_span_ns = (min(first, stamp), max(last, stamp))
    out.topics.update(stream.topics_seen)
    out.hashes.update(stream.hashes)
    for record in stream.metadata_named(RUN_RECORD):
        try:
            out.run_info = {k: strict_json.loads(v) for k, v in record.items()} | out.run_info
        except ValueError:
            raise RecordingUnreadable(f"{out.path}: its {RUN_RECORD} metadata is not JSON: the recording is "
                                      "damaged") from None
    if stream.truncation_reason:
        out.truncation_reason = "; ".join(filter(None, (out.truncation_reason, stream.truncation_reason)))


def _text(data: bytes, path: Path) -> str:
    """A description message's text; RecordingUnreadable (one line) when its bytes are not a string's."""
    try:
        return cdr_string(data)
    except (struct.error, UnicodeDecodeError):
        raise RecordingUnreadable(f"{path}: a {run_description.TOPIC} message is not a std_msgs/String: the "
                                  "recording is damaged") from None


def _complete(file: Path) -> bool:
    """Whether an MCAP file has its summary and footer."""
    with open(file, "rb") as stream:
        return scan_mcap(stream, file.stat().st_size).complete


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return ""


def _when(ns: int | None) -> str:
    import time
    if ns is None:
        return "-"
    return time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(ns / 1e9)) + f".{ns % 1_000_000_000 // 1_000_000:03d}"


def _run_line(info: dict) -> str:
    """The run's description in one line: system, scenario, the settings the run chose, the window."""
    if not info:
        return "not described (no arm_run record and no /arm/run_description)"
    changed = info.get("overrides") or {}
    settings = ", ".join(f"{k}={v}" for k, v in changed.items())
    window = info.get("window")
    return (f"{info.get('system', '?')} {info.get('scenario', '?')}" + (f" ({settings})" if settings else "")
            + (f"; window [{window[0]:g}, {window[1]:g}] s" if window else ""))


def text(summary: BagSummary) -> str:
    """The one-screen summary `arm info` prints, in the layout of `ros2 bag info`."""
    w = summary.whole
    lines = [f"Files:             {', '.join(f.path.name for f in summary.files)}",
             f"Bag size:          {_size(summary.size)} in {len(summary.files)} file{'s' * (len(summary.files) != 1)}",
             f"Storage id:        {summary.storage}",
             f"Duration:          {w.duration_s:.3f} s",
             f"Start:             {_when(w.first_ns)}",
             f"End:               {_when(w.last_ns)}",
             f"Messages:          {w.count}"]
    if summary.sim_span_ns:
        first, last = summary.sim_span_ns
        lines.append(f"Simulated time:    {first / 1e9:g} to {last / 1e9:g} s ({STATES} stamps)")
    lines.append(f"Run:               {_run_line(summary.run_info)}")
    for i, (name, span) in enumerate(sorted(summary.spans.items())):
        head = "Topic information: " if i == 0 else " " * 19
        lines.append(f"{head}Topic: {name} | Type: {summary.topics[name].type} | Count: {span.count} | "
                     f"Rate: {span.rate_hz:.1f} Hz")
    for f in summary.files:
        state = "" if f.complete else " (incomplete: arm reindex makes it whole)"
        lines.append(f"File:              {f.path.name} | {_size(f.size)} | {f.span.count} messages | "
                     f"{f.span.duration_s:.3f} s{state}")
    if summary.truncation_reason:
        lines.append(f"Truncated:         {summary.truncation_reason}")
    return "\n".join(lines)
