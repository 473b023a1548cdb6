"""arm_urdf.parameters: what every node holding a URDF arm's model takes (the file, gravity, a payload, a default
transmission) and what the sim adds, as docs/urdf.md states them and docs/parameters.md publishes them."""
import math

import pytest

from arm_bringup.params_doc import table
from arm_common.parameters import ParameterError, validate
from arm_urdf.parameters import URDF_MODEL_PARAMETERS, URDF_SIM_PARAMETERS

MODEL = ["urdf", "default_reduction", "gravity", "payload_mass", "payload_link", "payload_xyz"]


def test_the_model_parameters_and_their_defaults_no_payload_earths_gravity_down_z():
    assert [p.name for p in URDF_MODEL_PARAMETERS] == MODEL
    assert validate(URDF_MODEL_PARAMETERS, {}) == {
        "urdf": "", "default_reduction": 0.0, "gravity": [0.0, 0.0, -9.81], "payload_mass": 0.0,
        "payload_link": "", "payload_xyz": [0.0, 0.0, 0.0]}
    units = {p.name: p.unit for p in URDF_MODEL_PARAMETERS}
    assert (units["gravity"], units["payload_mass"], units["payload_xyz"]) == ("m/s²", "kg", "m")
    assert not any(p.live for p in URDF_MODEL_PARAMETERS + URDF_SIM_PARAMETERS)


def test_the_sim_takes_the_model_but_its_urdf_and_adds_its_start_and_integration():
    """The sim declares `urdf` among every system's sim parameters, so not here."""
    assert [p.name for p in URDF_SIM_PARAMETERS] == MODEL[1:] + ["q0", "substeps", "integrator"]
    assert URDF_SIM_PARAMETERS[:5] == URDF_MODEL_PARAMETERS[1:]
    values = validate(URDF_SIM_PARAMETERS, {})
    assert (values["q0"], values["substeps"], values["integrator"]) == ([], 10, "auto")


@pytest.mark.parametrize("name, good, bad", [
    ("default_reduction", [0.0, 1e6], [-1e-9, 1e6 + 1]),
    ("payload_mass", [0.0, 1e4], [-1e-9, 1e4 + 1]),
    ("gravity", [[-100.0, 0.0, 100.0]], [[0.0, -9.81], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -100.5], [100.5, 0, 0]]),
    ("payload_xyz", [[-100.0, 0.0, 100.0]], [[0.1, 0.2], [0.0, 0.0, 100.5], [-100.5, 0, 0]]),
])
def test_the_model_ranges(name, good, bad):
    for value in good:
        assert validate(URDF_MODEL_PARAMETERS, {name: value})[name] == value
    for value in bad:
        with pytest.raises(ParameterError, match=f"'{name}'"):
            validate(URDF_MODEL_PARAMETERS, {name: value})


@pytest.mark.parametrize("name, good, bad", [
    ("q0", [[], [-1e4, 1e4], [0.1] * 9], [[1e4 + 1], [-1e4 - 1]]),
    ("substeps", [1, 100_000], [0, 100_001, 2.5]),
    ("integrator", ["auto", "rk4", "exponential"], ["euler", ""]),
])
def test_the_sim_ranges(name, good, bad):
    for value in good:
        assert validate(URDF_SIM_PARAMETERS, {name: value})[name] == value
    for value in bad:
        with pytest.raises(ParameterError, match=f"'{name}'"):
            validate(URDF_SIM_PARAMETERS, {name: value})


def test_an_infinite_payload_or_reduction_is_refused():
    for name in ("default_reduction", "payload_mass"):
        with pytest.raises(ParameterError):
            validate(URDF_MODEL_PARAMETERS, {name: math.inf})


@pytest.mark.parametrize("heading, schema", [
    ("urdf: feedforward", URDF_MODEL_PARAMETERS), ("urdf: sim", URDF_SIM_PARAMETERS)])
def test_every_parameter_is_as_docs_parameters_md_publishes_it(published, heading, schema):
    """The published row (type, default, unit, range, description) begins with the schema's rendering; the last
    column is the default scenario's value."""
    rows = published(heading)
    assert list(rows) == [p.name for p in schema]
    for p, rendered in zip(schema, table(schema)[2:]):
        assert rows[p.name].startswith(rendered[:-1]), p.name
