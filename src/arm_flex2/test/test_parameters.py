"""The flex2 model's parameters: Table 2 of the source as every model-holding node declares it, and the
settings that read them (the simulated motors' k_t, whether the simulated arm is Table 2's)."""
import pytest

from arm_flex2.parameters import FLEX2_MODEL_PARAMETERS, PLANT_PREFIX, is_table2_arm, motor_k_t, plant_k_t

# Table 2 of the source: (value, SI unit).
TABLE2 = {"m1": (1.0, "kg"), "m2": (1.0, "kg"), "L1": (0.8, "m"), "L2": (0.8, "m"), "g": (9.8, "m/s²"),
          "k_t": (0.8, "N·m/A"), "k_s": (450.0, "N·m/rad"), "b_s": (510.0, "N·m·s/rad"), "k_a": (6.0, "N·m·s/rad"),
          "b_v": (0.02, "N·m·s/rad"), "J": (0.0002, "kg·m²")}


# The parameter reference's rows (docs/parameters.md, section 'flex2: lqr_pid'): what users read of each parameter.
MODEL_ROWS = """
| `variant` | str | `published` |  | `published`, `physical` | flex2 model variant (docs/flex2-model.md) |  |
| `m1` | float | `1` | kg | [1e-06, 1000] | mass at the end of link 1 |  |
| `m2` | float | `1` | kg | [1e-06, 1000] | mass at the end of link 2 |  |
| `L1` | float | `0.8` | m | [0.0001, 10] | length of link 1 |  |
| `L2` | float | `0.8` | m | [0.0001, 10] | length of link 2 |  |
| `k_s` | float | `450` | N·m/rad | [0, 1e+08] | joint stiffness |  |
| `b_s` | float | `510` | N·m·s/rad | [0, 1e+08] | joint damping |  |
| `k_a` | float | `6` | N·m·s/rad | [0, 1e+06] | link viscous friction |  |
| `b_v` | float | `0.02` | N·m·s/rad | [0, 1e+06] | motor viscous friction |  |
| `J` | float | `0.0002` | kg·m² | [1e-09, 1000] | motor inertia |  |
| `k_t` | float | `0.8` | N·m/A | [1e-06, 1000] | motor torque constant |  |
| `g` | float | `9.8` | m/s² | [0, 100] | gravity |  |
"""


def test_the_defaults_and_units_are_table2s():
    declared = {p.name: (p.default, p.unit) for p in FLEX2_MODEL_PARAMETERS if p.name != "variant"}
    assert declared == TABLE2
    assert all(p.type == "float" for p in FLEX2_MODEL_PARAMETERS if p.name in TABLE2)


def test_the_variant_is_published_unless_chosen():
    (variant,) = [p for p in FLEX2_MODEL_PARAMETERS if p.name == "variant"]
    assert variant.default == "published" and variant.choices == ("published", "physical")


def test_every_parameter_is_the_users_reference(parameter_reference):
    parameter_reference(FLEX2_MODEL_PARAMETERS, MODEL_ROWS, "flex2: lqr_pid")
    parameter_reference(FLEX2_MODEL_PARAMETERS, MODEL_ROWS, "flex2: sim")
    parameter_reference(FLEX2_MODEL_PARAMETERS, MODEL_ROWS, "flex2: feedforward")


def test_the_motors_k_t_is_the_models_unless_set_and_the_plants_may_differ():
    assert motor_k_t({}) == 0.8 and motor_k_t({"k_t": 0.6}) == 0.6
    assert plant_k_t({}) == 0.8 and plant_k_t({"k_t": 0.7}) == 0.7
    assert plant_k_t({"k_t": 0.8, "plant.k_t": 0.5}) == 0.5 and isinstance(plant_k_t({"plant.k_t": 1}), float)
    assert PLANT_PREFIX == "plant."


@pytest.mark.parametrize("settings, table2", [
    ({}, True), ({"k_t": 0.8}, True), ({"plant.k_s": 450.0}, True), ({"plant.k_s": 450}, True),
    ({"plant.variant": "physical"}, True),    # the variant is no parameter of Table 2
    ({"plant.m1": 1.1}, False), ({"plant.k_s": 430.0, "plant.m1": 1.0}, False),
    ({"plant.unknown": 3.0}, True),           # not a model parameter: the router refuses it elsewhere
])
def test_a_simulated_arm_is_table2s_unless_a_plant_setting_moves_it(settings, table2):
    assert is_table2_arm(settings) is table2


def test_a_perturbed_arm_is_no_table2_arm():
    assert not is_table2_arm({"plant.m1": 1.1}) and is_table2_arm({"k_t": 0.8})
