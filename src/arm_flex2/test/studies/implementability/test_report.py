"""implementability.md (arm_flex2.studies.implementability.report) from a result of known numbers."""
from arm_flex2.studies.implementability import report as r


def test_numbers_are_written_in_three_significant_digits_and_nothing_as_a_dash():
    assert (r.fmt(None), r.fmt("as is"), r.fmt(0), r.fmt(0.0), r.fmt(1.23456e-4), r.fmt(-2.5e6)) == \
        ("—", "as is", "0", "0", "0.000123", "-2.5e+06")
    assert r.fmt(1.23456, 4) == "1.235" and r.fmt(12345.0, 2) == "1.2e+04"


def test_a_limits_row_is_the_case_its_limits_and_the_spec(result):
    point, rotating = (c["case"] for c in result["cases"])
    assert r.limit_row(point, "published", result["cases"][0]["variants"]["published"]) == \
        "| point | published | 0.000576 | 0.000139 | 0.000169 | 0.000171 | 100 ms | 592 | ≈ 1.4e-4 |"
    assert r.limit_row(point, "physical", result["cases"][0]["variants"]["physical"]).endswith(
        "| 6.9e-05 | 6.98e-05 | 100 ms | 1449 | ≈ 6.5e-5 |")
    assert r.limit_row(rotating, "physical", result["cases"][1]["variants"]["physical"]) == \
        "| rotating m2=1 L2=0.10 | physical | 4.75e-06 | 4.75e-06 | 4.75e-06 | 4.81e-06 | 1 ms | 210 | ≈ 1–2e-6 |"
    unmeasured = dict(result["cases"][1]["variants"]["physical"], measured=None)
    assert r.limit_row(rotating, "physical", unmeasured) == \
        "| rotating m2=1 L2=0.10 | physical | 4.75e-06 | 4.75e-06 | — | — | — | — | ≈ 1–2e-6 |"


def test_a_dlqr_row_says_whether_it_diverged_or_had_no_design(result):
    stable, diverged = result["cases"][1]["variants"]["physical"]["dlqr"]
    assert r.dlqr_row(stable) == "| 1 | 0.004 | -0.0857 | -0.02 | -0.07 | 96.5 | 13.5 | -16.4 | 7.39 | no |"
    assert r.dlqr_row(diverged) == "| 5 | — | — | — | — | 2.2e+03 | 13.2 | — | — | yes (t = 0.005 s) |"
    no_design = result["cases"][1]["variants"]["published"]["dlqr"][1]
    assert r.dlqr_row(no_design) == ("| 5 | — | — | — | — | — | — | — | — | no design (LinAlgError: "
                                     + "x" * 47 + ") |")                # the solver's message, cut at 60 characters
    assert r.dlqr_row(dict(stable, e1=1.23456)).startswith("| 1 | 1.235 | ")


def test_the_cost_line_sums_the_cpu_time_and_spreads_it_over_the_workers(result):
    assert r.cost_line(result["meta"]) == (
        "Cost: 13.6 s wall with 2 worker process(es); CPU time 2.1 s (linear 0.5 s, measured 0.9 s, dlqr 0.7 s), "
        "i.e. ≈ 1 s wall on 2 free core(s). Plot: `implementability.png` (its data: `plot` in implementability.json).")
    assert "≈ 2 s wall on 0 free core(s)" in r.cost_line({**result["meta"], "workers": 0})


def test_the_page_holds_its_sections_in_order(result):
    lines = r.markdown(result).split("\n")
    assert lines[0] == r.TITLE == ("# flex2 implementability: the published gains as a sampled loop, and a sampled "
                                   "design")
    assert lines[1] == "" and lines[2].startswith("The published controller is a continuous-time law whose closed "
                                                  "loop has poles near −2.8·10⁶ s⁻¹.")
    limits = lines.index("## Largest stable zoh period with the published K")
    assert "(rotating: 41 samples over 0–20 s" in lines[limits + 2]
    assert lines[limits + 4] == ("- *measured*: bisection (2 %) with `arm_sim.twin` (the stack's numpy twin, "
                                 "`System.simulate`), zoh, pd; THE CRITERION. **Over the stated horizon only.**")
    header = limits + 6
    assert lines[header] == ("| case | variant | linear at x̃(t) [s] | linear incl. x(0) [s] | measured [s] | first "
                             "unstable [s] | horizon | steps | spec |") and lines[header + 1] == "|---" * 9 + "|"
    point, rotating = (c["case"] for c in result["cases"])
    assert lines[header + 2:header + 6] == [r.limit_row(c["case"], v, c["variants"][v]) for c in result["cases"]
                                            for v in ("published", "physical")]
    dlqr = lines.index("## dlqr design in zoh mode (pd_ff, physical feedforward)")
    assert lines[dlqr - 1] == "" and lines[dlqr + 1] == ""
    assert lines[dlqr + 2] == (
        "`gains=dlqr`: discrete LQR on the zero-order-hold model at Ts of the variant's linearisation at the point "
        "reference (with the case's m2, L2), Q = diag(10000.0, 1.0, 10000.0, 1.0, 100.0, 0.01, 100.0, 0.01), "
        "R = diag(1.0, 1.0). Runs of 2 s; errors e = x − x̃ (the tables' reading), signed value at the largest |e| "
        "over [1.5, 2] s; peak |U| over the whole run (the transient from x(0) = 0); steady U = mean over the window.")
    table = lines.index("### rotating m2=1 L2=0.10, physical")
    assert lines[table + 1:table + 7] == [
        "", "| Ts [ms] | e1 | e3 | e5 | e7 | peak U1 [A] | peak U2 [A] | steady U1 [A] | steady U2 [A] | diverged |",
        "|---" * 10 + "|", *[r.dlqr_row(row) for row in result["cases"][1]["variants"]["physical"]["dlqr"]], ""]
    assert [line for line in lines if line.startswith("### ")] == [
        "### point, published", "### point, physical", "### rotating m2=1 L2=0.10, published",
        "### rotating m2=1 L2=0.10, physical"]
    meaning = lines.index("## What it means")
    assert lines[meaning:meaning + 6] == ["## What it means", "", "- first sentence.", "- second sentence.", "",
                                          r.cost_line(result["meta"])]
    assert lines[-1] == ""
