"""arm_rrr.parameters: the arm's schema is Table 2 of the source in SI units, as docs/parameters.md publishes it,
and a node's configuration gives the arm it describes."""
import pytest

from arm_common.parameters import ParameterError, validate
from arm_rrr.model import RrrParams
from arm_rrr.parameters import JOINT_NAMES, MOTOR_NAMES, RRR_MODEL_PARAMETERS, RRR_MOTOR_PARAMETERS, \
    model_from_config

# Table 2 of the source (docs/rrr.md): unit links 0.10 m thick, masses 5, 2, 1 kg, g = 9.81 m/s².
TABLE2 = {"lengths": ([1.0, 1.0, 1.0], "m"), "masses": ([5.0, 2.0, 1.0], "kg"), "thickness": (0.1, "m"),
          "g": (9.81, "m/s²")}


def test_the_model_parameters_are_table_2_in_si_units():
    assert {p.name: (p.default, p.unit) for p in RRR_MODEL_PARAMETERS} == TABLE2


def test_the_motor_constant_makes_a_current_read_as_its_torque():
    (k_t,) = RRR_MOTOR_PARAMETERS
    assert (k_t.name, k_t.default, k_t.unit) == ("k_t", 1.0, "N·m/A")   # docs/rrr.md: k_t 1.0 N·m/A


@pytest.mark.parametrize("node, schema", [("rrr_reference", RRR_MODEL_PARAMETERS),
                                          ("rrr_controller", RRR_MODEL_PARAMETERS + RRR_MOTOR_PARAMETERS),
                                          ("sim", RRR_MODEL_PARAMETERS + RRR_MOTOR_PARAMETERS)])
def test_every_parameter_is_as_docs_parameters_md_publishes_it(published, node, schema):
    rows, as_published = published
    table = rows(f"rrr: {node}")
    for p in schema:
        assert as_published(p) == table[p.name], p.name


def test_the_bounds_refuse_a_link_too_short_and_a_negative_thickness():
    assert validate(RRR_MODEL_PARAMETERS, {"lengths": [1e-3, 1.0, 100.0]})["lengths"] == [1e-3, 1.0, 100.0]
    for bad in ({"lengths": [0.0, 1.0, 1.0]}, {"lengths": [1.0, 1.0]}, {"thickness": -0.01},
                {"masses": [5.0, 0.0, 1.0]}, {"g": 101.0}):
        with pytest.raises(ParameterError):
            validate(RRR_MODEL_PARAMETERS, bad)


def test_a_configuration_gives_its_arm_and_the_mass_matrix_asked_for():
    config = {"lengths": [0.9, 0.6, 0.4], "masses": [3.0, 1.5, 0.7], "thickness": 0.05, "g": 9.7}
    assert model_from_config(config) == RrrParams((0.9, 0.6, 0.4), 0.05, (3.0, 1.5, 0.7), 9.7, "textbook")
    assert model_from_config(config, "published").mass_matrix == "published"
    assert model_from_config(validate(RRR_MODEL_PARAMETERS, {})) == RrrParams()


def test_one_motor_per_joint():
    assert JOINT_NAMES == ("joint1", "joint2", "joint3")
    assert MOTOR_NAMES == ("motor1", "motor2", "motor3")
