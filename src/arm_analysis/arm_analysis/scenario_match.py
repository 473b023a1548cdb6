"""Which scenario a run that names none was: nodes started by hand (`ros2 run`, a user's launch file).

Every node records its resolved parameters on /arm/run_description, but only the launcher knows the scenario
(its name, settings and analysis window travel in the sim's `scenario`, `run_settings` and `window`). A run
whose sim names no scenario is that scenario of its system whose nodes, resolved as `arm run` resolves them,
have exactly the parameters the nodes recorded: then its report has the scenario's title, window and published
columns, as the same run from `arm run` has. The parameters that only say how the run was started are not
compared (DESCRIBING). No ROS here.
"""
from __future__ import annotations

from collections.abc import Mapping

from arm_common.run_description import WHOLE_RUN

# The sim's parameters that describe the run or its start, not the arm or its control.
DESCRIBING = frozenset({"scenario", "run_settings", "window", "wait_for_nodes", "progress_every_s"})


def same_parameters(resolved: Mapping, recorded: Mapping) -> bool:
    """Whether a node's resolved parameters are those it recorded (DESCRIBING left out)."""
    def kept(params):
        return {k: v for k, v in params.items() if k not in DESCRIBING}
    return kept(resolved) == kept(recorded)


def matching_scenario(system_name: str, recorded: Mapping[str, Mapping]):
    """The first scenario (arm_common.scenarios, in their listed order) of `system_name` whose resolved nodes
    are all among `recorded` (node name -> its recorded parameters) with the same parameters; None if none."""
    from arm_common import scenarios, system
    for scn in scenarios.available():
        if scn.system != system_name:
            continue
        try:
            nodes = system.resolve(scn.system, scn.settings)
        except (ValueError, LookupError, ImportError):   # a scenario this install cannot resolve
            continue
        if all(n.name in recorded and same_parameters(n.params, recorded[n.name]) for n in nodes):
            return scn
    return None


def described(run_info: dict) -> dict:
    """`run_info` (arm_common.run_description.run_info) with the scenario, its settings and window filled in
    from the matching scenario when the run names none; as it was otherwise."""
    if run_info.get("scenario") or "system" not in run_info or not run_info.get("nodes"):
        return run_info
    scn = matching_scenario(run_info["system"], run_info["nodes"])
    if scn is None:
        return run_info
    found = {"scenario": scn.name, "settings": dict(scn.settings)}
    if tuple(scn.window) != WHOLE_RUN:   # as the sim's description says it: no window, the whole run
        found["window"] = list(scn.window)
    return {**run_info, **found}
