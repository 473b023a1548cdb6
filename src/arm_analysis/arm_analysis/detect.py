"""Which system made a recording: the run's metadata record, else the joint names of its first /joint_states."""
from __future__ import annotations

import json

from arm_common import system


def detect_recording(path) -> str:
    from arm_common.cdr import joint_state_layout
    from arm_recording.bag_reader import first_metadata, read_bag
    record = first_metadata(path, "arm_run")
    if record is not None and "system" in record:
        return json.loads(record["system"])
    states = read_bag(path, topics=(), raw_topics=("/joint_states",)).raw.get("/joint_states", [])
    found = system.by_joint_names(joint_state_layout(states[0][1]).names) if states else None
    if found is None:
        raise ValueError(f"cannot tell the system of {path} (no arm_run metadata, and its joint names match no "
                         f"single installed system); pass --system ({', '.join(system.names())})")
    return found.name
