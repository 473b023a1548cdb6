"""implementability.md: the study's result (`arm_flex2.studies.implementability.study`) as a page, its
sections the zoh limits of the published K per case and variant, the dlqr table per case and variant, what it
means (the summary) and what the study cost."""
from __future__ import annotations

from arm_flex2.analysis import POSITION_ERRORS

TITLE = "# flex2 implementability: the published gains as a sampled loop, and a sampled design"
# docs/flex2-model.md's values of the limit, for the reader's comparison; every rotating case's is ≈ 1–2e-6 s.
SPEC = {("point", "published"): "≈ 1.4e-4", ("point", "physical"): "≈ 6.5e-5"}
ROTATING_SPEC = "≈ 1–2e-6"


def fmt(v, digits=3) -> str:
    """A number in `digits` significant digits; None as "—", text as it is, zero as "0"."""
    if v is None:
        return "—"
    if isinstance(v, str):
        return v
    if v == 0:
        return "0"
    return f"{v:.{digits}g}"


def _introduction() -> list[str]:
    return [TITLE, "",
            "The published controller is a continuous-time law whose closed loop has poles near "
            "−2.8·10⁶ s⁻¹. This report asks the question the dissertation does not: at which control period "
            "Ts can it run as a plain sampled loop (`command=zoh`: one current per step, held), and what a "
            "design for a sampled loop (`gains=dlqr`) achieves at practical periods.", ""]


def limit_row(case: dict, variant: str, entry: dict) -> str:
    """One case and variant's row of the limits' table: linear (at x̃, with x(0)), measured and its bracket."""
    m = entry.get("measured") or {}
    horizon = f"{m['horizon_s'] * 1e3:.3g} ms" if m else "—"
    return (f"| {case['name']} | {variant} | {fmt(entry['linear']['at_reference'])} | "
            f"{fmt(entry['linear']['with_start'])} | {fmt(m.get('limit'))} | "
            f"{fmt(m.get('first_unstable'))} | {horizon} | {m.get('steps_at_limit', '—')} | "
            f"{SPEC.get((case['reference'], variant), ROTATING_SPEC)} |")


def _limits_section(result: dict) -> list[str]:
    lines = ["## Largest stable zoh period with the published K", "",
             "- *linear at x̃(t)*: Ad − Bd·K Schur-stable at the linearisation about the reference state at every "
             f"sampled t (rotating: {result['meta']['t_samples_rotating']} samples over 0–20 s, the reference "
             "velocities in the Coriolis terms; the worst sample is always t = 0, θ2 = 0: the straight arm, "
             "where det M = m1 m2 L1² L2² + m2² L1² L2² sin²θ2 is smallest and the links' modes fastest).",
             "- *linear incl. x(0)*: the same, worst also over x(0) = 0, where every run starts.",
             f"- *measured*: bisection (2 %) with `arm_sim.twin` (the stack's numpy twin, `System.simulate`), zoh, "
             f"pd; {result['meta']['criterion']}. **Over the stated horizon only.**", "",
             "| case | variant | linear at x̃(t) [s] | linear incl. x(0) [s] | measured [s] | first unstable [s] "
             "| horizon | steps | spec |", "|---|---|---|---|---|---|---|---|---|"]
    for entry in result["cases"]:
        lines += [limit_row(entry["case"], v, entry["variants"][v]) for v in result["variants"]]
    return lines


def dlqr_row(r: dict) -> str:
    """One row of a dlqr table: Ts [ms], the errors, peak and steady currents, and whether it diverged."""
    up = r["U_peak"] or [None, None]
    us = r["U_steady"] or [None, None]
    if r["status"] == "stable":
        div = "no"
    elif r["status"] == "diverged":
        div = f"yes (t = {r['diverged_at']:.3g} s)"
    else:
        div = f"no design ({r['error'][:60]})"
    return (f"| {r['Ts'] * 1e3:g} | " + " | ".join(fmt(r[k], 4) for k in POSITION_ERRORS)
            + f" | {fmt(up[0])} | {fmt(up[1])} | {fmt(us[0])} | {fmt(us[1])} | {div} |")


def _dlqr_section(result: dict) -> list[str]:
    meta = result["meta"]
    lines = ["", "## dlqr design in zoh mode (pd_ff, physical feedforward)", "",
             f"`gains=dlqr`: discrete LQR on the zero-order-hold model at Ts of the variant's linearisation at the "
             f"point reference (with the case's m2, L2), Q = diag{tuple(meta['DLQR_Q'])}, "
             f"R = diag{tuple(meta['DLQR_R'])}. Runs of {meta['duration']:g} s; errors "
             f"e = x − x̃ (the tables' reading), signed value at the largest |e| over "
             f"[{meta['window'][0]:g}, {meta['window'][1]:g}] s; peak |U| over the whole run "
             f"(the transient from x(0) = 0); steady U = mean over the window.", ""]
    for entry in result["cases"]:
        for v in result["variants"]:
            lines += [f"### {entry['case']['name']}, {v}", "",
                      "| Ts [ms] | e1 | e3 | e5 | e7 | peak U1 [A] | peak U2 [A] | steady U1 [A] | steady U2 [A] | "
                      "diverged |", "|---|---|---|---|---|---|---|---|---|---|"]
            lines += [dlqr_row(r) for r in entry["variants"][v]["dlqr"]] + [""]
    return lines


def cost_line(meta: dict) -> str:
    """The study's wall and CPU time, and the wall time it would take on its workers' free cores."""
    cpu = meta["cpu_linear_s"] + meta["cpu_measured_s"] + meta["cpu_dlqr_s"]
    return (f"Cost: {meta['wall_s']:.1f} s wall with {meta['workers']} worker process(es); CPU time "
            f"{cpu:.1f} s (linear {meta['cpu_linear_s']:.1f} s, measured {meta['cpu_measured_s']:.1f} s, "
            f"dlqr {meta['cpu_dlqr_s']:.1f} s), i.e. ≈ {cpu / max(meta['workers'], 1):.0f} s wall on "
            f"{meta['workers']} free core(s). "
            "Plot: `implementability.png` (its data: `plot` in implementability.json).")


def markdown(result: dict) -> str:
    """implementability.md's text."""
    lines = _introduction() + _limits_section(result) + _dlqr_section(result)
    lines += ["## What it means", ""] + [f"- {s}" for s in result["summary"]] + [""]
    lines += [cost_line(result["meta"]), ""]
    return "\n".join(lines)
