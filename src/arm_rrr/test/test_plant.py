"""arm_rrr.plant: the simulator's plant applies k_t times the held current to the rigid arm."""
import numpy as np

from arm_common.motor_law import MotorLaw
from arm_common.parameters import validate
from arm_common.system import get as get_system
from arm_rrr.model import RrrParams, RrrPlant
from arm_rrr.parameters import JOINT_NAMES, RRR_MODEL_PARAMETERS, RRR_MOTOR_PARAMETERS
from arm_rrr.plant import RRR_SIM_PARAMETERS, plant_from_config
from arm_sim.parameters import sim_schema


def test_plant_applies_k_t_times_the_held_current():
    config = validate(sim_schema("rrr"), {"system": "rrr", "command": "zoh", "k_t": 0.5, "q0": [0.3, 1.0, -0.5]})
    plant = get_system("rrr").make_plant(config)
    assert not plant.supports_policy and plant.motor_names == ("motor1", "motor2", "motor3")
    x0 = plant.initial_state()
    assert np.array_equal(x0, [0.3, 1.0, -0.5, 0.0, 0.0, 0.0])
    current = np.array([40.0, -8.0, 6.0])
    x1 = plant.step(x0, MotorLaw(current=current))
    assert np.array_equal(x1, RrrPlant().step(x0, 0.5 * current, 1e-3))
    q, qd, torque = plant.measure(x1, current)
    assert np.array_equal(q, x1[:3]) and np.array_equal(qd, x1[3:]) and np.array_equal(torque, 0.5 * current)


def test_plant_is_the_rigid_arm_whatever_the_planner_uses():
    assert "mass_matrix" not in {p.name for p in sim_schema("rrr")}
    plant = get_system("rrr").make_plant(validate(sim_schema("rrr"), {"system": "rrr"}))
    assert plant.plant.params.mass_matrix == "textbook"




def test_the_arm_friction_substeps_and_period_of_the_configuration_reach_the_plant():
    config = validate(sim_schema("rrr"), {"system": "rrr", "Ts": 2e-3, "lengths": [0.9, 0.6, 0.4],
                                          "friction": [0.5, 0.2, 0.1], "max_substep": 1e-3, "k_t": 2.0})
    plant = plant_from_config(config)
    assert plant.plant.params == RrrParams(lengths=(0.9, 0.6, 0.4))
    assert plant.plant.friction.tolist() == [0.5, 0.2, 0.1] and plant.plant.max_substep == 1e-3
    assert plant.joint_names == JOINT_NAMES and plant.period == 2e-3
    x0 = plant.initial_state()
    expected = RrrPlant(RrrParams(lengths=(0.9, 0.6, 0.4)), friction=(0.5, 0.2, 0.1), max_substep=1e-3).step(
        x0, 2.0 * np.array([1.0, 2.0, 3.0]), 2e-3)
    assert np.array_equal(plant.step(x0, MotorLaw(current=np.array([1.0, 2.0, 3.0]))), expected)


def test_the_sims_own_parameters():
    """At rest on q0 (the stack sets the planned start); no friction, as the source; RK4 sub-steps of at most
    0.25 ms (4 per 1 ms step, docs/rrr.md)."""
    p = {q.name: q for q in RRR_SIM_PARAMETERS}
    assert (p["q0"].default, p["q0"].unit, p["q0"].length) == ([0.0, 0.0, 0.0], "rad", 3)
    assert (p["friction"].default, p["friction"].unit, p["friction"].min) == ([0.0, 0.0, 0.0], "N·m·s/rad", 0.0)
    assert (p["max_substep"].default, p["max_substep"].unit) == (2.5e-4, "s")
    assert RRR_SIM_PARAMETERS[:5] == RRR_MODEL_PARAMETERS + RRR_MOTOR_PARAMETERS


def test_the_sims_parameters_are_as_docs_parameters_md_publishes_them(published):
    rows, as_published = published
    table = rows("rrr: sim")
    assert list(table) == [p.name for p in RRR_SIM_PARAMETERS]
    for p in RRR_SIM_PARAMETERS:
        assert as_published(p) == table[p.name], p.name
