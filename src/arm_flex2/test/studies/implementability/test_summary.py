"""The implementability study's conclusions (arm_flex2.studies.implementability.summary), read from a result of
known numbers."""
from arm_flex2.studies.implementability import summary as s


def test_the_zoh_limits_sentence_names_the_most_forgiving_and_the_worst_case(result):
    (text,) = s.zoh_limits_sentence(result)
    assert text == ("The published gains are not implementable as a sampled loop at realistic rates: the most "
                    "forgiving case (point, published) needs Ts ≤ 0.00017 s (5.92 kHz), the worst (rotating m2=1 "
                    "L2=0.10, published) Ts ≤ 4.3e-06 s (0.234 MHz). A 1 kHz loop is 5.92× to 234× too slow.")
    for entry in result["cases"]:
        for v in entry["variants"].values():
            v["measured"] = None
    assert s.zoh_limits_sentence(result) == []


def test_the_rows_at_a_period_are_every_case_and_variants_at_it(result):
    rows = s.rows_at(result, 1e-3)
    assert [(name, v, r["Ts"]) for name, v, r in rows] == [
        ("point", "published", 1e-3), ("point", "physical", 1e-3), ("rotating m2=1 L2=0.10", "published", 1e-3),
        ("rotating m2=1 L2=0.10", "physical", 1e-3)]
    assert len(s.rows_at(result, 5e-3)) == 4 and s.rows_at(result, 2e-3) == []
    assert s.rows_at(result, 1e-3 + 5e-13) == rows and s.rows_at(result, 1e-3 + 2e-12) == []


def test_the_physical_sentences_give_the_stable_runs_numbers_and_the_diverged_ones(result):
    rows = s.rows_at(result, 1e-3)
    assert s.physical_sentences(rows) == [
        "The dlqr design at Ts = 1 ms is implementable on the physical variant: stable in 2 of 2 cases, position "
        "errors up to 0.0857 rad over the window, peak currents up to 140 A (in the transient from x(0) = 0) and "
        "up to 21 A (mean over the window) — instead of ~10⁶ A for the published K.",
        "point (physical, 1 ms): e1/e3/e5/e7 = 0.01/-0.02/0.03/-0.04 rad, peak 90/140 A, steady -21/4.5 A.",
        "rotating m2=1 L2=0.10 (physical, 1 ms): e1/e3/e5/e7 = 0.004/-0.0857/-0.02/-0.07 rad, peak 96.5/13.5 A, "
        "steady -16.4/7.39 A."]
    at_5ms = s.rows_at(result, 5e-3)
    assert s.physical_sentences(at_5ms)[0].startswith("The dlqr design at Ts = 1 ms is implementable on the "
                                                      "physical variant: stable in 1 of 2 cases, position errors "
                                                      "up to 0.04 rad")
    assert s.physical_sentences(at_5ms)[-1] == "rotating m2=1 L2=0.10 (physical, 1 ms): diverged."
    only_diverged = [x for x in at_5ms if x[2]["diverged"]]
    assert s.physical_sentences(only_diverged) == ["rotating m2=1 L2=0.10 (physical, 1 ms): diverged."]
    assert s.physical_sentences([]) == []


def test_the_published_sentence_counts_the_runs_that_diverge_or_stay_far(result):
    (text,) = s.published_sentence(s.rows_at(result, 1e-3))
    assert text == ("On the published variant the same design is no reference: 2 of 2 cases diverge or keep errors "
                    "above 0.5 rad at 1 ms — its motor must hold k_s(θM + θ), which modest gains cannot "
                    "(docs/flex2-model.md).")
    near = [(n, v, {**r, "max_abs_position_error": 0.5}) for n, v, r in s.rows_at(result, 1e-3) if not r["diverged"]]
    assert s.published_sentence(near)[0].startswith("On the published variant the same design is no reference: "
                                                    "0 of 1 cases")
    assert s.published_sentence([x for x in s.rows_at(result, 1e-3) if x[1] == "physical"]) == []


def test_the_spread_sentence_lists_the_unstable_runs_and_the_change_with_Ts(result):
    assert s.spread_sentence(result, "physical") == (
        "dlqr, physical variant, across Ts ∈ [1, 5] ms: no stable run: rotating m2=1 L2=0.10 at 5 ms; where stable, "
        "the largest position error changes with Ts by at most 0 % (point).")
    assert s.spread_sentence(result, "published") == (
        "dlqr, published variant, across Ts ∈ [1, 5] ms: no stable run: rotating m2=1 L2=0.10 at 1 ms, rotating "
        "m2=1 L2=0.10 at 5 ms; where stable, the largest position error changes with Ts by at most 28 % (point).")


def test_the_spread_sentence_counts_many_unstable_runs_and_needs_two_stable_ones(result):
    rows = result["cases"][0]["variants"]["physical"]["dlqr"]
    for case in result["cases"]:
        case["variants"]["physical"]["dlqr"] = [dict(r, diverged=True, Ts=Ts) for r in rows
                                                for Ts in (1e-3, 5e-3, 1e-2)]
    assert s.spread_sentence(result, "physical") == ("dlqr, physical variant, across Ts ∈ [1, 5] ms: no stable run: "
                                                     "12 of 12 runs.")
    result["cases"][0]["variants"]["physical"]["dlqr"] = [dict(rows[1], max_abs_position_error=0.5)]
    assert s.spread_sentence(result, "physical").endswith("no stable run: 6 of 7 runs.")
    result["cases"][1]["variants"]["physical"]["dlqr"] = [dict(rows[1], diverged=True)]
    assert s.spread_sentence(result, "physical").endswith("no stable run: rotating m2=1 L2=0.10 at 5 ms.")


def test_the_summary_is_every_sentence_in_order(result):
    rows = s.rows_at(result, 1e-3)
    assert s.PRACTICAL_TS == 1e-3 and s.NO_REFERENCE_ERROR == 0.5
    assert s.summary(result) == (s.zoh_limits_sentence(result) + s.physical_sentences(rows)
                                 + s.published_sentence(rows)
                                 + [s.spread_sentence(result, "published"), s.spread_sentence(result, "physical")])
