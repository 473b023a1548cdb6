"""arm_rrr.control_parameters: the schemas of rrr_reference and rrr_controller, as docs/rrr.md states their
defaults and docs/parameters.md publishes them, with bounds that keep a run meaningful."""
import math

import pytest

from arm_common.parameters import ParameterError, validate
from arm_rrr.control_parameters import METHODS, RRR_CONTROLLER_PARAMETERS, RRR_REFERENCE_PARAMETERS
from arm_rrr.parameters import RRR_MODEL_PARAMETERS, RRR_MOTOR_PARAMETERS


def by_name(schema):
    return {p.name: p for p in schema}


def test_the_methods_are_the_five_resolutions_of_table_4():
    assert METHODS == ("local_weighted", "local_unweighted", "global_weighted", "global_unweighted", "nonredundant")
    assert by_name(RRR_REFERENCE_PARAMETERS)["method"].choices == METHODS


def test_the_reference_defaults_are_case_1a_on_the_sources_grid():
    """docs/rrr.md: mass_matrix textbook, Ts 0.001 s, duration 2.0 s (the square takes 2 s); case 1a plans k = 0,
    α_1A = 0; the later vertices default to case 5's 60°, 45°, 22.5°, 18°."""
    p = by_name(RRR_REFERENCE_PARAMETERS)
    assert (p["method"].default, p["mass_matrix"].default, p["k"].default, p["alpha_1a"].default) == \
        ("local_weighted", "textbook", 0.0, 0.0)
    assert p["mass_matrix"].choices == ("textbook", "published")
    assert p["later_alphas"].default == pytest.approx([math.radians(a) for a in (60.0, 45.0, 22.5, 18.0)], rel=1e-15)
    assert (p["Ts"].default, p["Ts"].unit, p["duration"].default, p["duration"].unit) == (0.001, "s", 2.0, "s")


def test_the_reference_bounds():
    """k ∈ [0, 1] (the source's gravity weight); orientations in [−π, π] rad; four later vertices; a step of
    10 µs to 10 ms; at most the 2 s of the square."""
    p = by_name(RRR_REFERENCE_PARAMETERS)
    assert (p["k"].min, p["k"].max) == (0.0, 1.0)
    for name in ("alpha_1a", "later_alphas"):
        assert (p[name].min, p[name].max, p[name].unit) == (-math.pi, math.pi, "rad")
    assert p["later_alphas"].length == 4
    assert (p["Ts"].min, p["Ts"].max) == (1e-5, 0.01)
    assert (p["duration"].min, p["duration"].max) == (1e-3, 2.0)
    with pytest.raises(ParameterError, match="'duration'"):
        validate(RRR_REFERENCE_PARAMETERS, {"duration": 2.001})


def test_the_controller_defaults_are_critically_damped_error_dynamics_at_30_rad_s():
    """docs/rrr.md: omega_n 30 rad/s, zeta 1 (ë + 2ζω ė + ω² e = 0)."""
    p = by_name(RRR_CONTROLLER_PARAMETERS)
    assert (p["omega_n"].default, p["omega_n"].unit, p["zeta"].default, p["zeta"].unit) == (30.0, "rad/s", 1.0, "")
    assert (p["omega_n"].min, p["omega_n"].max, p["zeta"].min, p["zeta"].max) == (1e-3, 1e4, 0.0, 100.0)


def test_both_nodes_hold_the_arms_model_and_the_controller_its_motors():
    assert RRR_REFERENCE_PARAMETERS[:len(RRR_MODEL_PARAMETERS)] == RRR_MODEL_PARAMETERS
    assert RRR_CONTROLLER_PARAMETERS[:5] == RRR_MODEL_PARAMETERS + RRR_MOTOR_PARAMETERS


@pytest.mark.parametrize("node, schema", [("rrr_reference", RRR_REFERENCE_PARAMETERS),
                                          ("rrr_controller", RRR_CONTROLLER_PARAMETERS)])
def test_every_parameter_is_as_docs_parameters_md_publishes_it(published, node, schema):
    rows, as_published = published
    table = rows(f"rrr: {node}")
    assert list(table) == [p.name for p in schema]
    for p in schema:
        assert as_published(p) == table[p.name], p.name
