"""A recording as numpy arrays paired by stamp: the one loader every analysis reads through.

    from arm_analysis import load             # the function; the module is arm_analysis.recording
    rec = load("bags/flex2-point_...")        # a bag directory or a bare .mcap (ours, or `ros2 bag record`'s)
    rec.system, rec.scenario, rec.settings     # the run's metadata (the arm_run record)
    rec.t, rec.joint_states.position           # (n,) s and (n, joints), columns named by rec.joint_states.names
    rec.topic("/arm/current/feedback").effort  # any per-step topic the same way
    rec.report()                               # the system's report of it (a dict; nothing is written)
    part = load("bags/long_...", t0=600, t1=660)   # only the steps stamped 600 s to 660 s: memory for those

Every per-step topic (JointState, one-point JointTrajectory, Clock) is read straight from its CDR bytes
(arm_recording.cdr_arrays), lazily, one row per header stamp: the first copy of a stamp is the one the
stack used (a re-sent message is a copy), later copies are counted in `Series.duplicates`.
/diagnostics and /arm/controller_design are decoded. A recording that was cut short is read up to its last
complete record, and says so (`truncated`, `truncation_reason`), also after `arm reindex`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from arm_analysis.scenario_match import described
from arm_common import run_description, strict_json
from arm_common.cdr import stamp_of
from arm_common.errors import ArmError
from arm_recording import cdr_arrays
from arm_recording.bag_reader import read_bag
from arm_recording.bag_writer import LOST_RECORD

JOINT_STATE = "sensor_msgs/msg/JointState"
TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
CLOCK = "rosgraph_msgs/msg/Clock"
# type -> (its CDR layout, the names of its double sequences); Clock has a stamp only
PER_STEP = {
    JOINT_STATE: (cdr_arrays.joint_state_layout, ("position", "velocity", "effort")),
    TRAJECTORY: (cdr_arrays.trajectory_layout, ("position", "velocity", "acceleration", "effort")),
    CLOCK: (None, ()),
}
DECODED = ("/diagnostics", "/arm/controller_design", run_description.TOPIC)


class NotAnalysable(ArmError, ValueError):
    """The recording lacks what an analysis needs (a topic, a joint, a sample in the window): bad input (exit 2)."""


@dataclass(frozen=True, eq=False)
class Series:
    """One per-step topic: a row per stamp (ascending), a column per name in every field's array."""

    topic: str
    stamps_ns: np.ndarray          # int64
    names: tuple[str, ...]
    fields: dict                   # field name -> (n, len(names)) float array
    duplicates: int = 0            # later copies of a stamp, dropped
    malformed: int = 0             # messages whose bytes were not the topic's CDR, left out

    @property
    def t(self) -> np.ndarray:
        return self.stamps_ns / 1e9

    def __len__(self) -> int:
        return len(self.stamps_ns)

    def __getattr__(self, name):
        # rec.joint_states.position: the fields as attributes (only called when normal lookup fails)
        fields = self.__dict__.get("fields")
        if fields is None or name.startswith("__"):
            raise AttributeError(name)
        if name in fields:
            return fields[name]
        raise AttributeError(f"{self.topic} has no field {name!r} (fields: {', '.join(fields)})")

    def columns(self, field: str, names, what: str | None = None) -> np.ndarray:
        """(n, len(names)): `field`'s columns of these names, in this order."""
        if field not in self.fields:
            raise NotAnalysable(f"{what or self.topic} has no field {field!r} (fields: {', '.join(self.fields)})")
        index = {n: i for i, n in enumerate(self.names)}
        missing = [n for n in names if n not in index]
        if missing:
            raise NotAnalysable(f"joints {missing} missing from {what or self.topic} (names: {list(self.names)})")
        return self.fields[field][:, [index[n] for n in names]]

    def at(self, stamps_ns) -> "Series":
        """The rows at these stamps, in their order; NaN where this topic has no message of that stamp."""
        stamps_ns = np.asarray(stamps_ns, dtype=np.int64)
        pos = np.searchsorted(self.stamps_ns, stamps_ns)
        pos = np.minimum(pos, max(len(self) - 1, 0))
        found = (self.stamps_ns[pos] == stamps_ns) if len(self) else np.zeros(len(stamps_ns), bool)
        fields = {}
        for name, values in self.fields.items():
            out = np.full((len(stamps_ns), values.shape[1]), np.nan)
            out[found] = values[pos[found]]
            fields[name] = out
        return Series(self.topic, stamps_ns, self.names, fields, self.duplicates, self.malformed)

    def has(self, stamps_ns) -> np.ndarray:
        """Whether this topic has a message of each stamp."""
        return np.isin(np.asarray(stamps_ns, dtype=np.int64), self.stamps_ns)

    def __repr__(self) -> str:
        span = f", {self.t[0]:g}–{self.t[-1]:g} s" if len(self) else ""
        dup = f", {self.duplicates} duplicates dropped" if self.duplicates else ""
        dup += f", {self.malformed} malformed left out" if self.malformed else ""
        return (f"Series({self.topic}: {len(self)} stamps{span}{dup}; names {list(self.names)}; "
                f"fields {list(self.fields)})")


def series_of(topic: str, type_name: str, raws: list[bytes]) -> Series:
    """The first copy of each stamp of one topic's raw CDR messages, as arrays."""
    if type_name not in PER_STEP:
        raise NotAnalysable(f"{topic} ({type_name or 'unknown type'}) is not a per-step topic; the loader reads "
                         f"{', '.join(PER_STEP)}")
    layout_of, field_names = PER_STEP[type_name]
    malformed = []     # bytes that are not the topic's CDR: left out, as the nodes drop them on arrival
    if layout_of is None:
        stamped = [raw for raw in raws if len(raw) >= cdr_arrays.STAMPED_MIN_BYTES]
        malformed = [None] * (len(raws) - len(stamped))
        stamps, names, arrays = cdr_arrays.clock_stamps(stamped), [], []
    else:
        stamps, names, arrays = cdr_arrays.series(raws, layout_of, lambda i, reason: malformed.append(reason))
    first = cdr_arrays.first_of_each_stamp(stamps)
    if not arrays:
        arrays = [np.zeros((len(stamps), 0)) for _ in field_names]
    return Series(topic, stamps[first], tuple(names), {f: a[first] for f, a in zip(field_names, arrays)},
                  len(stamps) - len(first), len(malformed))


def last_status_values(diagnostics: list, status_name: str) -> dict:
    """The key/values of the last /diagnostics status called `status_name` ({} when none)."""
    values = {}
    for d in diagnostics:
        if d["name"] == status_name:
            values = d["values"]
    return values


@dataclass(eq=False)
class Recording:
    """One run's recording (module docstring). `run_info` is the arm_run record ({} in a foreign bag)."""

    path: Path
    run_info: dict = field(default_factory=dict)     # scenario, system, settings, window, nodes' params,
                                                     # parameter_changes (live, with the time they took effect)
    design: dict | None = None                       # the last /arm/controller_design
    diagnostics: list = field(default_factory=list)  # [{name, message, values}] in arrival order
    truncated: bool = False
    truncation_reason: str = ""
    topic_types: dict = field(default_factory=dict)  # every per-step topic -> its type
    raw: dict = field(default_factory=dict, repr=False)     # per-step topic -> [CDR bytes] in log order
    _series: dict = field(default_factory=dict, repr=False)

    # -- the run's metadata ----------------------------------------------------------------------------
    @property
    def system(self) -> str:
        """The system that made it: the metadata's, else the one whose joints /joint_states names."""
        from arm_common import system
        if "system" in self.run_info:
            if self.run_info["system"] not in system.names():   # another install's, or a damaged record
                raise NotAnalysable(f"{self.path} was made by system {self.run_info['system']!r}, which is not "
                                    f"installed here; pass --system ({', '.join(system.names())})")
            return self.run_info["system"]
        names = self.joint_states.names if "/joint_states" in self.raw else ()
        found = system.by_joint_names(names) if names else None
        if found is None:
            raise NotAnalysable(f"cannot tell the system of {self.path} (no arm_run metadata, and its joint names "
                             f"match no single installed system); pass --system ({', '.join(system.names())})")
        return found.name

    @property
    def scenario(self) -> str:
        return self.run_info.get("scenario", "unknown")

    @property
    def settings(self) -> dict:
        return self.run_info.get("settings", {})

    @property
    def window(self) -> tuple | None:
        """The scenario's analysis window [s], if the recording says."""
        return tuple(self.run_info["window"]) if "window" in self.run_info else None

    @property
    def parameter_changes(self) -> list:
        """The live parameter changes of the run: [{t [s], node, name, value}] in time order."""
        return self.run_info.get("parameter_changes", [])

    def node(self, name: str) -> dict:
        """The resolved parameters of one node of the run ({} when the recording does not say)."""
        return self.run_info.get("nodes", {}).get(name, {})

    def status(self, name: str) -> dict:
        """The key/values of the last /diagnostics status of `name` (e.g. "sim", "current_driver")."""
        return last_status_values(self.diagnostics, name)

    def status_message(self, name: str) -> str:
        return next((d["message"] for d in reversed(self.diagnostics) if d["name"] == name), "")

    # -- the per-step topics ---------------------------------------------------------------------------
    def topic(self, name: str) -> Series:
        """A per-step topic as arrays, one row per stamp (an empty Series when none was recorded)."""
        if name not in self._series:
            if name not in self.raw:
                raise NotAnalysable(f"no per-step topic {name} in {self.path} (topics: {', '.join(self.raw)})")
            self._series[name] = series_of(name, self.topic_types.get(name, ""), self.raw[name])
        return self._series[name]

    def has(self, name: str) -> bool:
        """Whether the recording holds messages of this topic."""
        return bool(self.raw.get(name))

    @property
    def topics(self) -> dict:
        """Every per-step topic -> its message count (copies included)."""
        return {name: len(raws) for name, raws in self.raw.items()}

    @property
    def joint_states(self) -> Series:
        return self.topic("/joint_states")

    @property
    def reference(self) -> Series:
        return self.topic("/arm/reference")

    @property
    def t(self) -> np.ndarray:
        """The stamps of /joint_states [s]."""
        return self.joint_states.t

    def paired(self, *topics: str) -> tuple[np.ndarray, list[Series]]:
        """(stamps_ns, [each topic's Series]) at the stamps every one of the topics has."""
        series = [self.topic(name) for name in topics]
        common = series[0].stamps_ns
        for s in series[1:]:
            common = np.intersect1d(common, s.stamps_ns)
        return common, [s.at(common) for s in series]

    # -- reports ---------------------------------------------------------------------------------------
    def report_module(self, system_name: str | None = None):
        from arm_common import system
        return system.get(system_name or self.system).load("report")

    def report(self, window=None, system_name: str | None = None) -> dict:
        """The system's report of this recording, computed here; nothing is written."""
        return self.report_module(system_name).report_of(self, window)

    def write_report(self, out, window=None, plots: bool = True, system_name: str | None = None) -> dict:
        """The report, written into the folder `out` (report.json, report.md, the plots)."""
        return self.report_module(system_name).analyse_recording(self, window, plots, out)

    def __repr__(self) -> str:
        lines = [f"Recording {self.path}"]
        if self.run_info:
            overrides = self.run_info.get("overrides", {})
            lines.append(f"  {self.run_info.get('system', '?')} {self.scenario}"
                         + (f" ({', '.join(f'{k}={v}' for k, v in overrides.items())})" if overrides else ""))
        else:
            lines.append("  no arm_run metadata (a foreign recording)")
        if self.has("/joint_states"):
            js = self.joint_states
            lines.append(f"  t = {js.t[0]:g}–{js.t[-1]:g} s, {len(js)} states; joints {list(js.names)}")
        lines.append("  topics: " + ", ".join(f"{name} ({n})" for name, n in self.topics.items()))
        if self.design:
            lines.append(f"  controller design: {', '.join(self.design)}")
        if self.truncated:
            lines.append(f"  TRUNCATED: {self.truncation_reason}")
        return "\n".join(lines)


def _json(text: str, what: str):
    """What the recording stored as JSON; NotAnalysable (one line, exit 2) when it is damaged."""
    try:
        return strict_json.loads(text)
    except ValueError as err:
        raise NotAnalysable(f"{what} is not JSON ({err}): the recording is damaged") from None


def stamp_between(t0: float | None, t1: float | None):
    """A test of a per-step message's CDR bytes: its header stamp within [t0, t1] s (None: unbounded), or None
    when both are None. A message too short to hold a stamp is kept (the loader counts it malformed)."""
    if t0 is None and t1 is None:
        return None
    lo = -math.inf if t0 is None else round(t0 * 1e9)
    hi = math.inf if t1 is None else round(t1 * 1e9)
    return lambda raw: len(raw) < cdr_arrays.STAMPED_MIN_BYTES or lo <= stamp_of(raw) <= hi


def load(path, t0: float | None = None, t1: float | None = None) -> Recording:
    """Read a bag directory, a bare .mcap or a sqlite3 bag into a Recording (module docstring); with `t0` /
    `t1` [s], only the per-step messages stamped within [t0, t1], so that the memory is that of the slice (the
    recording is still read through, one chunk at a time)."""
    return recording_of(path, read_bag(path, topics=DECODED, raw_types=PER_STEP, keep_raw=stamp_between(t0, t1)))


def recording_of(path, bag) -> Recording:
    """The Recording of what was read of a bag (an arm_recording.bag_reader.Bag: the per-step topics raw, the
    DECODED ones decoded)."""
    rec = Recording(Path(path), truncated=bag.truncated, truncation_reason=bag.truncation_reason or "",
                    topic_types={t: bag.topic_types.get(t, "") for t in bag.raw},
                    raw={t: [data for _, data in items] for t, items in bag.raw.items()})
    for record in bag.metadata_named("arm_run"):
        rec.run_info = {k: _json(v, f"{path}: the arm_run metadata's {k!r}") for k, v in record.items()}
    # What the nodes said about the run, recorded like any topic: it wins over the launcher's record, so
    # that a bag from `ros2 launch`, `ros2 run` or a topic-by-topic copy reads as `arm run`'s does.
    try:
        rec.run_info.update(run_description.run_info(msg.data for _, msg in
                                                     bag.messages.get(run_description.TOPIC, [])))
    except run_description.DamagedDescription as err:
        raise NotAnalysable(f"{path}: {run_description.TOPIC} {err}: the recording is damaged") from None
    rec.run_info = described(rec.run_info)   # nodes started by hand name no scenario
    for _, msg in bag.messages.get("/arm/controller_design", []):
        rec.design = _json(msg.data, f"{path}: a /arm/controller_design message")
    rec.diagnostics = [{"name": s.name, "message": s.message, "values": {v.key: v.value for v in s.values}}
                       for _, msg in bag.messages.get("/diagnostics", []) for s in msg.status]
    for record in bag.metadata_named("arm_reindex"):   # reindexed after a kill: a complete file, its tail lost
        rec.truncated, rec.truncation_reason = True, f"reindexed after: {record['truncated']}"
    for record in bag.metadata_named(LOST_RECORD):      # the recorder stalled: a gap inside the recording
        lost = "the recorder lost " + ", ".join(f"{n} {topic}" for topic, n in record.items()) + " messages"
        rec.truncated = True
        rec.truncation_reason = f"{rec.truncation_reason}; {lost}" if rec.truncation_reason else lost
    return rec


def as_recording(source) -> Recording:
    """A Recording as it is, or the one at a path."""
    return source if isinstance(source, Recording) else load(source)
