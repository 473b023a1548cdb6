"""The run's description, published by the nodes themselves on /arm/run_description (no ROS here).

Every node publishes one `std_msgs/String` (JSON) when it starts: its name, its resolved parameters and which
of them are live; and one more each time a live change takes effect, with the stamp of the first step that
used it. The topic is transient-local like /robot_description, so any recorder that joins the run keeps it
(ours, `ros2 bag record -a`, a topic-by-topic copy). The sim's parameters carry what only the launcher knew:
the scenario, its settings and the analysis window. `run_info(messages)` rebuilds from them the description
the analysis reads, so a bag started by `ros2 launch`, `ros2 run` or `arm run` is analysed the same way.
"""
from __future__ import annotations

import math
from typing import Iterable

from arm_common import strict_json

TOPIC = "/arm/run_description"
TYPE = "std_msgs/msg/String"
DEPTH = 100    # start-up messages plus live changes, kept for a late recorder
WHOLE_RUN = (0.0, math.inf)


def message(node: str, parameters: dict, live: Iterable[str], changed_at_ns: int | None = None,
            changed: dict | None = None) -> str:
    """The JSON text of one node's description (`changed_at_ns`: None at start, else the step of a change)."""
    return strict_json.dumps({"node": node, "parameters": parameters, "live": sorted(live),
                              "changed_at_ns": changed_at_ns, "changed": changed or {}})


def sim_description(scenario: str, settings: dict, window) -> dict:
    """The sim parameters that describe the run: the scenario's name, its settings (JSON) and window [s]."""
    return {"scenario": scenario, "run_settings": strict_json.dumps(settings, sort_keys=True),
            "window": [float(v) for v in window]}


def describe_run(nodes: list, scenario) -> list:
    """The nodes of `scenario` (an arm_common.scenarios.Scenario) with the description in the sim's
    parameters, however the run is then started (`arm run`, the launch files, the exported parameter files)."""
    import dataclasses
    extra = sim_description(scenario.name, scenario.settings, scenario.window)
    return [dataclasses.replace(n, params={**n.params, **extra}) if n.name == "sim" else n for n in nodes]


class DamagedDescription(ValueError):
    """A description message that is not what `message` writes (the text says which and why)."""


def _parsed(text: str) -> dict:
    """One message, checked against the shape `message` writes."""
    try:
        item = strict_json.loads(text)
    except ValueError as err:
        raise DamagedDescription(f"not JSON ({err})") from None
    if not isinstance(item, dict) or not isinstance(item.get("node"), str):
        raise DamagedDescription("no node name")
    at, changed = item.get("changed_at_ns"), item.get("changed", {})
    if at is None and not isinstance(item.get("parameters"), dict):
        raise DamagedDescription(f"node {item['node']!r}: no parameters")
    if at is not None and (not isinstance(at, int) or isinstance(at, bool) or not isinstance(changed, dict)):
        raise DamagedDescription(f"node {item['node']!r}: a change without an integer stamp and its values")
    return item


def _sim_fields(sim: dict) -> dict:
    """The run's system, scenario, settings and window from the sim's parameters."""
    info = {}
    if "system" in sim:
        info["system"] = sim["system"]
    if sim.get("scenario"):
        info["scenario"] = sim["scenario"]
    if sim.get("run_settings"):
        try:
            info["settings"] = strict_json.loads(sim["run_settings"])
        except (TypeError, ValueError) as err:
            raise DamagedDescription(f"the sim's run_settings are not JSON ({err})") from None
    window = sim.get("window")
    if window is not None:
        if not (isinstance(window, list) and len(window) == 2
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in window)):
            raise DamagedDescription(f"the sim's window {window!r} is not two numbers")
        if tuple(window) != WHOLE_RUN:
            info["window"] = list(window)
    return info


def run_info(texts: Iterable[str]) -> dict:
    """{system, scenario, settings, window, nodes, parameter_changes} from the recorded description messages
    ({} when there are none: a recording made before the topic existed, or by a foreign stack).
    DamagedDescription names the first message that is not what the nodes write."""
    nodes, changes = {}, []
    for i, text in enumerate(texts):
        try:
            item = _parsed(text)
        except DamagedDescription as err:
            raise DamagedDescription(f"message {i + 1}: {err}") from None
        if item.get("changed_at_ns") is None:
            nodes.setdefault(item["node"], item["parameters"])
        else:
            changes += [{"t": item["changed_at_ns"] * 1e-9, "node": item["node"], "name": str(name), "value": value}
                        for name, value in sorted(item["changed"].items())]
    if not nodes:
        return {}
    info = {"nodes": nodes, "parameter_changes": sorted(changes, key=lambda c: c["t"])}
    return {**info, **_sim_fields(nodes.get("sim", {}))}
