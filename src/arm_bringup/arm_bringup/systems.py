"""The systems the stack runs, each with its scenario→nodes function and its report module.

Entries are import paths so that a system's code is loaded only when it is used.
  stack:  settings dict -> list[NodeSpec]
  report: module with `analyse_recording(path, window=None, plots=True) -> dict` (writes report.json,
          report.md and the plots next to the recording) and `markdown(report) -> str`
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass


@dataclass(frozen=True)
class System:
    stack: str
    report: str


SYSTEMS = {
    "flex2": System("arm_bringup.stacks:flex2_nodes", "arm_bringup.flex2_report"),
    "rpp": System("arm_bringup.rpp_stack:rpp_nodes", "arm_bringup.rpp_report"),
    "rrr": System("arm_bringup.rrr_stack:rrr_nodes", "arm_bringup.rrr_report"),
}


def _load(path: str):
    module, _, attr = path.partition(":")
    mod = importlib.import_module(module)
    return getattr(mod, attr) if attr else mod


def system(name: str) -> System:
    if name not in SYSTEMS:
        raise ValueError(f"unknown system {name!r}; known: {', '.join(SYSTEMS)}")
    return SYSTEMS[name]


def stack_function(name: str):
    return _load(system(name).stack)


def report_module(name: str):
    return _load(system(name).report)


def detect_recording(path) -> str:
    """The system of a recording on disk: from the run's metadata (no message is decoded), else from the
    joint names of its first /joint_states."""
    import json

    from arm_bringup.bag_reader import first_metadata, read_bag
    from arm_common.cdr import joint_state_layout
    record = first_metadata(path, "arm_run")
    if record is not None and "system" in record:
        return json.loads(record["system"])
    states = read_bag(path, topics=(), raw_topics=("/joint_states",)).raw.get("/joint_states", [])
    names = set(joint_state_layout(states[0][1]).names) if states else set()
    if {"link1", "link2", "motor1", "motor2"} <= names:
        return "flex2"
    raise ValueError("cannot tell the system of this recording (no arm_run metadata); pass --system")
