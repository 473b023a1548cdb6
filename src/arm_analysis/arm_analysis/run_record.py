"""What every system's analysis reads the same way from a recording: the run's metadata, the controller
design, the /diagnostics statuses, and whether the file was cut short (also after a reindex)."""
from __future__ import annotations

import json
from dataclasses import dataclass, field


@dataclass
class RunRecord:
    run_info: dict = field(default_factory=dict)     # scenario, settings, nodes' parameters (arm_run)
    design: dict | None = None                       # the last /arm/controller_design
    diagnostics: list = field(default_factory=list)  # [{name, message, values}] in arrival order
    truncated: bool = False
    truncation_reason: str = ""


def last_status_values(diagnostics: list, status_name: str) -> dict:
    """The key/values of the last /diagnostics status called `status_name` ({} when none)."""
    values = {}
    for d in diagnostics:
        if d["name"] == status_name:
            values = d["values"]
    return values


def run_record(bag) -> RunRecord:
    """From a `bag_reader.Bag` read with /diagnostics and /arm/controller_design decoded."""
    rec = RunRecord(truncated=bag.truncated, truncation_reason=bag.truncation_reason or "")
    for record in bag.metadata_named("arm_run"):
        rec.run_info = {k: json.loads(v) for k, v in record.items()}
    for _, msg in bag.messages.get("/arm/controller_design", []):
        rec.design = json.loads(msg.data)
    rec.diagnostics = [{"name": s.name, "message": s.message, "values": {v.key: v.value for v in s.values}}
                       for _, msg in bag.messages.get("/diagnostics", []) for s in msg.status]
    for record in bag.metadata_named("arm_reindex"):   # reindexed after a kill: a complete file, its tail lost
        rec.truncated, rec.truncation_reason = True, f"reindexed after: {record['truncated']}"
    return rec
