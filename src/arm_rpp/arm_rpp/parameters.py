"""The rpp model's parameters and the layout of its measured state: declared once for every node that holds the
model (sim, controller)."""
from __future__ import annotations

import numpy as np

from arm_common.parameters import Param
from arm_rpp.model import JOINT_NAMES, MODELS, RppPlant

MOTOR_NAMES = ("motor1", "motor2", "motor3")

# Declared once for every node that holds the rpp model (sim, controller).
RPP_MODEL_PARAMETERS = (
    Param("model", "str", "transfer_function", "decoupled joint models: eqs 20-22, or section 3.2 as printed "
          "(docs/rpp.md)", choices=MODELS),
    Param("k_t", "float_array", [1.0, 1.0, 1.0], "motor constant of each joint (torque or force per ampere)",
          "N·m/A, N/A, N/A", min=1e-6, max=1e6, length=3),
)
def measured_entries(plant: RppPlant) -> tuple[tuple[str, int, int], ...]:
    """(name, index of its position in x, index of its velocity in x) of every /joint_states entry, in order."""
    entries, aux = [], []
    for j, name in enumerate(JOINT_NAMES):
        sl = plant.joint_slice(j)
        entries.append((name, sl.start, sl.start + 1))
        size = sl.stop - sl.start
        if size == 4:
            aux.append((f"{name}_aux", sl.start + 2, sl.start + 3))
        elif size != 2:
            raise ValueError(f"{name}: a {size}-state joint model has no (position, velocity) layout")
    return tuple(entries + aux)


def state_from_measurement(entries, names, position, velocity, n_states: int) -> np.ndarray:
    """The plant state x from /joint_states arrays (by name, any order): inverse of ``RppSimPlant.measure``."""
    index = {n: i for i, n in enumerate(names)}
    x = np.empty(n_states)
    for name, p, v in entries:
        i = index[name]
        x[p], x[v] = position[i], velocity[i]
    return x
