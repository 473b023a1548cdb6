"""A recording's report by its own system: the one call `arm run`, `arm analyze` and a notebook make.

    from arm_analysis import analyze
    report, module = analyze("bags/flex2-point_...", window=(15, 20), plots=False)
    print(module.markdown(report))

The system is the one the recording names (its arm_run record), else the one whose joints /joint_states
carries (`arm_common.system.by_joint_names`); the report module is that system's `report` field. A recording
longer than CHUNK_S of simulated time goes to a report module that says `STREAMS = True` as its path, which it
reads stretch by stretch (arm_flex2.streamed); to the others loaded whole.
"""
from __future__ import annotations

from pathlib import Path

from arm_analysis.recording import NotAnalysable, load
from arm_analysis.recording_chunks import first_stretch

CHUNK_S = 30.0   # [s]: a recording longer than this is long (arm_analysis.recording_chunks); a 20 s run is not
from arm_common import system


def analyze(path, window=None, plots: bool = True, system_name: str | None = None, out: Path | None = None):
    """(report dict, the report's module): the analysis of the recording at `path`, written into `out` (None:
    beside the recording; with plots=False only report.json and report.md)."""
    rec, long = first_stretch(path, CHUNK_S)
    if not rec.has("/joint_states"):   # a run that ended before step 0 (a node failed in its start-up)
        raise NotAnalysable(f"{path}: no step was recorded (no /joint_states in the recording)")
    module = system.get(system_name or rec.system).load("report")
    if not long:                       # one stretch: it is the whole recording
        return module.analyse_recording(rec, window, plots, out), module
    del rec                            # a long one is read again, stretch by stretch, by a report that streams
    return module.analyse_recording(path if getattr(module, "STREAMS", False) else load(path), window, plots,
                                    out), module
