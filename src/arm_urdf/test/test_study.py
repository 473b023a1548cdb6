"""arm_urdf.study: the panda-elasticity sweep, its two runs and its summary, on reports of known numbers."""
import math

import pytest

from arm_analysis.study import SweepRun
from arm_urdf.study import SWEEP, VARIANTS, PandaElasticity


def report(errors: dict, currents: dict, twists: dict | None = None) -> dict:
    out = {"errors": {j: {"max_abs": m, "rms": r} for j, (m, r) in errors.items()},
           "currents": {k: {"peak_abs": m, "rms": r} for k, (m, r) in currents.items()}}
    if twists is not None:
        out["spring_twist"] = twists
    return out


RIGID = report({"panda_joint1": (2e-3, 5e-4)}, {"panda_joint1_motor": (4.0, 1.5)})
ELASTIC = report({"panda_joint1": (3e-3, 1e-3)}, {"panda_joint1_motor": (5.0, 1.2)}, {"panda_joint1_motor": 1.25e-4})


def test_two_runs_of_panda_move_rigid_then_elastic_with_the_settings_given():
    assert VARIANTS == {"rigid": "panda", "elastic": "panda-elastic"}
    assert isinstance(SWEEP, PandaElasticity)
    assert SWEEP.runs({"duration": 2.0}) == [
        SweepRun("rigid", "panda-move", {"duration": 2.0, "urdf": "panda"}),
        SweepRun("elastic", "panda-move", {"duration": 2.0, "urdf": "panda-elastic"})]
    assert SWEEP.runs({}) == [SweepRun("rigid", "panda-move", {"urdf": "panda"}),
                              SweepRun("elastic", "panda-move", {"urdf": "panda-elastic"})]


def test_the_urdf_is_the_sweeps_own_to_set():
    with pytest.raises(ValueError, match="^panda-elasticity sets each run's urdf itself; do not --set urdf$"):
        SWEEP.runs({"urdf": "flex2"})


def test_the_table_sets_each_joint_and_motor_side_by_side_with_the_elastic_to_rigid_ratio():
    """Ratios by hand: 3e-3 / 2e-3 = 1.50, 1e-3 / 5e-4 = 2.00, 5 / 4 = 1.25, 1.2 / 1.5 = 0.80."""
    assert PandaElasticity.table(RIGID, ELASTIC) == [
        "| joint | largest error rigid [rad] | elastic | ×  | RMS error rigid | elastic | × |",
        "|---|---|---|---|---|---|---|",
        "| panda_joint1 | 2.000e-03 | 3.000e-03 | 1.50 | 5.000e-04 | 1.000e-03 | 2.00 |",
        "",
        "| motor | peak current rigid [A] | elastic | × | RMS current rigid [A] | elastic | × |",
        "|---|---|---|---|---|---|---|",
        "| panda_joint1_motor | 4 | 5 | 1.25 | 1.5 | 1.2 | 0.80 |",
        "",
        "Largest spring twist of the elastic run: panda_joint1_motor 1.250e-04 rad."]


def test_a_missing_or_non_finite_number_and_a_ratio_to_zero_are_a_dash():
    rigid = report({"j": (0.0, None)}, {"m": (math.inf, 0.0)})
    elastic = report({"j": (math.nan, 1e-3)}, {"m": (2.0, 0.5)}, {})
    table = PandaElasticity.table(rigid, elastic)
    assert table[2] == "| j | 0.000e+00 | – | – | – | 1.000e-03 | – |"
    assert table[6] == "| m | – | 2 | 0.00 | 0 | 0.5 | – |"
    assert len(table) == 7   # no twist recorded: no sentence


def test_the_summary_of_both_runs():
    text = SWEEP.summarize({"rigid": RIGID, "elastic": ELASTIC}, {}, out_dir=None)
    assert text == "\n".join(["# panda-elasticity: the Panda's move with rigid and with series-elastic joints", ""]
                             + PandaElasticity.table(RIGID, ELASTIC)) + "\n"


def test_the_summary_with_a_run_missing_names_what_it_has_and_the_failures():
    text = SWEEP.summarize({"rigid": RIGID}, {"elastic": "the sim diverged\nTraceback ...", "other": ""}, None)
    assert text == ("# panda-elasticity: the Panda's move with rigid and with series-elastic joints\n\n"
                    "Needs both runs; have rigid.\n\n## Failed runs\n\n- elastic: the sim diverged\n- other: \n")
    assert "Needs both runs; have none." in SWEEP.summarize({}, {}, None)
    assert SWEEP.summarize({"rigid": RIGID, "elastic": ELASTIC, "extra": RIGID}, {}, None).splitlines()[2] == \
        "Needs both runs; have rigid, elastic, extra."


def test_the_twists_of_several_springs_are_one_sentence():
    elastic = {**ELASTIC, "spring_twist": {"m1": 1e-4, "m2": math.nan}}
    assert PandaElasticity.table(RIGID, elastic)[-1] == \
        "Largest spring twist of the elastic run: m1 1.000e-04 rad, m2 – rad."
