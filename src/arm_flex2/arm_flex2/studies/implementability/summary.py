"""What the implementability study means, in sentences read from its result: how far the published K is from a
sampled loop, what the dlqr design achieves at Ts = 1 ms on each variant, and how its error moves with Ts."""
from __future__ import annotations

from arm_flex2.analysis import POSITION_ERRORS

PRACTICAL_TS = 1e-3          # s: the period the sentences on the dlqr design are about
NO_REFERENCE_ERROR = 0.5     # rad: a window error above it makes a design no reference


def zoh_limits_sentence(result: dict) -> list[str]:
    """The most forgiving and the worst measured limit, as periods, rates and the factor a 1 kHz loop misses."""
    measured = [(e["case"]["name"], v, e["variants"][v]["measured"]["limit"])
                for e in result["cases"] for v in result["variants"] if e["variants"][v].get("measured")]
    if not measured:
        return []
    name, v, best = max(measured, key=lambda m: m[2])
    worst = min(measured, key=lambda m: m[2])
    return [f"The published gains are not implementable as a sampled loop at realistic rates: the most "
            f"forgiving case ({name}, {v}) needs Ts ≤ {best:.2g} s ({1 / best / 1e3:.3g} kHz), the "
            f"worst ({worst[0]}, {worst[1]}) Ts ≤ {worst[2]:.2g} s ({1 / worst[2] / 1e6:.3g} MHz). "
            f"A 1 kHz loop is {1e-3 / best:.3g}× to {1e-3 / worst[2]:.3g}× too slow."]


def rows_at(result: dict, Ts: float) -> list[tuple[str, str, dict]]:
    """(case name, variant, dlqr row) of every case and variant at the period Ts [s]."""
    return [(e["case"]["name"], v, r) for e in result["cases"] for v in result["variants"]
            for r in e["variants"][v]["dlqr"] if abs(r["Ts"] - Ts) < 1e-12]


def physical_sentences(rows: list[tuple[str, str, dict]]) -> list[str]:
    """The physical variant's dlqr runs at 1 ms: the largest error and currents of the stable ones, each stable
    case's numbers, and each case that diverged."""
    phys = [x for x in rows if x[1] == "physical"]
    stable = [x for x in phys if not x[2]["diverged"]]
    out = []
    if stable:
        emax = max(x[2]["max_abs_position_error"] for x in stable)
        upk = max(max(x[2]["U_peak"]) for x in stable)
        ust = max(max(abs(u) for u in x[2]["U_steady"]) for x in stable)
        out.append(f"The dlqr design at Ts = 1 ms is implementable on the physical variant: stable in "
                   f"{len(stable)} of {len(phys)} cases, position errors up to {emax:.3g} rad over the "
                   f"window, peak currents up to {upk:.3g} A (in the transient from x(0) = 0) and up to "
                   f"{ust:.3g} A (mean over the window) — instead of ~10⁶ A for the published K.")
    for name, _, r in stable:
        out.append(f"{name} (physical, 1 ms): e1/e3/e5/e7 = "
                   + "/".join(f"{r[k]:.3g}" for k in POSITION_ERRORS)
                   + f" rad, peak {r['U_peak'][0]:.3g}/{r['U_peak'][1]:.3g} A, steady "
                   f"{r['U_steady'][0]:.3g}/{r['U_steady'][1]:.3g} A.")
    out += [f"{name} (physical, 1 ms): diverged." for name, _, r in phys if r["diverged"]]
    return out


def published_sentence(rows: list[tuple[str, str, dict]]) -> list[str]:
    """How many of the published variant's dlqr runs at 1 ms diverge or keep errors above 0.5 rad."""
    pub = [x for x in rows if x[1] == "published"]
    if not pub:
        return []
    bad = [x for x in pub if x[2]["diverged"] or x[2]["max_abs_position_error"] > NO_REFERENCE_ERROR]
    return [f"On the published variant the same design is no reference: {len(bad)} of {len(pub)} "
            f"cases diverge or keep errors above 0.5 rad at 1 ms — its motor must hold "
            f"k_s(θM + θ), which modest gains cannot (docs/flex2-model.md)."]


def spread_sentence(result: dict, variant: str) -> str:
    """A variant's dlqr runs over every Ts: those that were not stable, and how much the largest error of the
    stable ones changes with Ts (the case where it changes most)."""
    spreads, unstable, n_rows = [], [], 0
    for e in result["cases"]:
        rows = e["variants"][variant]["dlqr"]
        n_rows += len(rows)
        ok = [r for r in rows if not r["diverged"]]
        unstable += [f"{e['case']['name']} at {r['Ts'] * 1e3:g} ms" for r in rows if r["diverged"]]
        if len(ok) > 1:
            errs = [r["max_abs_position_error"] for r in ok]
            spreads.append((max(errs) / min(errs) - 1.0, e["case"]["name"]))
    failed = ("none" if not unstable else ", ".join(unstable) if len(unstable) <= 4
              else f"{len(unstable)} of {n_rows} runs")
    ts_range = f"Ts ∈ [{min(result['meta']['Ts_list']) * 1e3:g}, {max(result['meta']['Ts_list']) * 1e3:g}] ms"
    text = f"dlqr, {variant} variant, across {ts_range}: no stable run: {failed}"
    if spreads:
        worst = max(spreads)
        text += (f"; where stable, the largest position error changes with Ts by at most "
                 f"{100 * worst[0]:.3g} % ({worst[1]})")
    return text + "."


def summary(result: dict) -> list[str]:
    """The "What it means" sentences of implementability.md."""
    rows = rows_at(result, PRACTICAL_TS)
    return (zoh_limits_sentence(result) + physical_sentences(rows) + published_sentence(rows)
            + [spread_sentence(result, v) for v in result["variants"]])
