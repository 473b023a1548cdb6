"""arm_rpp.control_parameters: the schemas of rpp_reference and rpp_controller as docs/rpp.md states their defaults
and docs/parameters.md publishes them."""
import math

import pytest

from arm_common.parameters import ParameterError, validate
from arm_rpp.control_parameters import RPP_CONTROLLER_PARAMETERS, RPP_REFERENCE_PARAMETERS
from arm_rpp.parameters import RPP_MODEL_PARAMETERS


def by_name(schema):
    return {p.name: p for p in schema}


def test_the_reference_is_the_sources_step_of_10_every_millisecond():
    p = by_name(RPP_REFERENCE_PARAMETERS)
    assert list(p) == ["step", "Ts"]
    assert (p["step"].default, p["step"].unit, p["step"].min, p["step"].max) == (10.0, "rad, m, m", 1e-3, 1e4)
    assert (p["Ts"].default, p["Ts"].unit) == (1e-3, "s")


def test_the_controller_defaults_leave_the_sources_results_unchanged():
    """docs/rpp.md: eq 9 as printed with the published LQR gains as the alternatives' defaults; N = 1000, no
    effort limit (so anti-windup never acts), conditional integration."""
    p = by_name(RPP_CONTROLLER_PARAMETERS)
    assert p["controller"].default == "pid_parallel"
    assert p["controller"].choices == ("pid_parallel", "pid_interactive", "pid_textbook_parallel",
                                       "pid_textbook_series", "lqr")
    assert (p["lqr_gains"].default, p["lqr_gains"].choices) == ("published", ("published", "reproducing_weights",
                                                                               "printed_weights"))
    assert (p["derivative_filter_n"].default, p["derivative_filter_n"].min, p["derivative_filter_n"].allow_inf) == \
        (1000.0, 1e-3, True)
    assert (p["effort_limit"].default, p["effort_limit"].unit, p["effort_limit"].min, p["effort_limit"].allow_inf) \
        == (math.inf, "N·m, N", 1e-6, True)
    assert (p["anti_windup"].default, p["anti_windup"].choices) == ("conditional",
                                                                    ("conditional", "back_calculation", "none"))
    assert (p["Ts"].default, p["Ts"].unit) == (1e-3, "s")
    assert RPP_CONTROLLER_PARAMETERS[:2] == RPP_MODEL_PARAMETERS


def test_an_unfiltered_derivative_and_an_unlimited_effort_are_allowed():
    values = validate(RPP_CONTROLLER_PARAMETERS, {"derivative_filter_n": math.inf, "effort_limit": math.inf})
    assert values["derivative_filter_n"] == values["effort_limit"] == math.inf
    with pytest.raises(ParameterError, match="'derivative_filter_n'"):
        validate(RPP_CONTROLLER_PARAMETERS, {"derivative_filter_n": 0.0})


@pytest.mark.parametrize("node, schema", [("rpp_reference", RPP_REFERENCE_PARAMETERS),
                                          ("rpp_controller", RPP_CONTROLLER_PARAMETERS)])
def test_every_parameter_is_as_docs_parameters_md_publishes_it(published, node, schema):
    rows, as_published = published
    table = rows(f"rpp: {node}")
    assert list(table) == [p.name for p in schema]
    for p in schema:
        assert as_published(p) == table[p.name], p.name
