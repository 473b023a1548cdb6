"""The plants the simulator runs: each system's parameter schema and its plant factory.

A plant offers `joint_names`, `motor_names`, `supports_policy`, `initial_state()`, `step(x, law)` (law: a
`MotorLaw`; zoh commands carry only `current`), and `measure(x, current) -> (position, velocity, effort)`
for /joint_states. Entries are import paths: a system's code loads only when it runs.
"""
from __future__ import annotations

import importlib

from arm_sim.parameters import FLEX2_SIM_PARAMETERS, SIM_COMMON_PARAMETERS

PLANTS = {
    "flex2": ("arm_sim.parameters:FLEX2_SIM_PARAMETERS", "arm_sim.flex2_model:plant_from_config"),
    "rpp": ("arm_sim.rpp_plant:RPP_SIM_PARAMETERS", "arm_sim.rpp_plant:plant_from_config"),
    "rrr": ("arm_sim.rrr_plant:RRR_SIM_PARAMETERS", "arm_sim.rrr_plant:plant_from_config"),
}


def _load(path: str):
    module, _, attr = path.partition(":")
    return getattr(importlib.import_module(module), attr)


def sim_schema(system: str) -> tuple:
    if system not in PLANTS:
        raise ValueError(f"unknown system {system!r}; known: {', '.join(PLANTS)}")
    return SIM_COMMON_PARAMETERS + _load(PLANTS[system][0])


def make_plant(system: str, config: dict):
    return _load(PLANTS[system][1])(config)


__all__ = ["sim_schema", "make_plant", "FLEX2_SIM_PARAMETERS"]
