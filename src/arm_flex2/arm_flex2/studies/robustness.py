"""`arm sweep flex2-robustness --samples N [--seed S]`: the three flex2 controllers on plants that are not the model.

Each sample draws the plant's spring stiffness k_s, motor inertia J, link masses m1, m2, link lengths L1, L2
(the links' inertia is m·L² for these point masses) and motor constant k_t independently and log-normally
around the run's nominal values (Table 2 unless `--set` changes them): median = the nominal value, σ of its
logarithm = `spread` (default 0.1, so 68 % of the draws lie within about ±10 %). Every controller meets the
same plants. The drawn values reach the sim alone (`plant.<name>` settings): the controllers, their gains and
the feedforward keep the nominal model. Base case: flex2-point as published (Table 3's case, policy mode),
plus one nominal run per controller.

The summary gives, per controller, the distribution of Table 3's statistic (largest signed error over
[15, 20] s) and of the peak motor current, the fraction of unstable runs (diverged: exit 3), and the
parameters ranked by Spearman's rank correlation with |e1| and |e5| over the stable runs.
Settings (`--set`): samples, seed, spread, controllers=pd,pd_ff,pid_ff; anything else passes to every run.
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from arm_flex2.analysis import POSITION_ERRORS
from arm_flex2.published_tables import TABLE3
from arm_analysis import report_writer
from arm_analysis.report_writer import null_non_finite
from arm_analysis.study import SweepRun
from arm_common.errors import EXIT_DIVERGED
from arm_flex2.parameters import FLEX2_MODEL_PARAMETERS, PLANT_PREFIX

CONTROLLERS = ("pd", "pd_ff", "pid_ff")
PERTURBED = ("k_s", "J", "m1", "m2", "L1", "L2", "k_t")
STUDY_KEYS = ("samples", "seed", "spread", "controllers")
DEFAULT_SAMPLES, DEFAULT_SEED, DEFAULT_SPREAD = 12, 0, 0.1
PERCENTILES = (5, 25, 50, 75, 95)
SENSITIVITY_ERRORS = ("e1", "e5")
SIGNIFICANT = 6   # digits kept of a drawn value: readable settings, far below any effect


def nominal(sets: dict) -> dict:
    defaults = {p.name: p.default for p in FLEX2_MODEL_PARAMETERS}
    return {name: float(sets.get(name, defaults[name])) for name in PERTURBED}


def draw_plants(samples: int, seed: int, spread: float, centre: dict) -> list[dict]:
    """`samples` plants, each {parameter: value}: log-normal, median `centre`, σ(ln) = `spread`."""
    rng = np.random.default_rng(seed)
    z = rng.standard_normal((samples, len(PERTURBED)))
    return [{name: float(f"{centre[name] * math.exp(spread * z[i, j]):.{SIGNIFICANT}g}")
             for j, name in enumerate(PERTURBED)} for i in range(samples)]


def _controllers(sets: dict) -> tuple:
    chosen = tuple(c for c in str(sets.get("controllers", ",".join(CONTROLLERS))).split(",") if c)
    unknown = [c for c in chosen if c not in CONTROLLERS]
    if unknown or not chosen:
        raise ValueError(f"controllers={sets.get('controllers')!r}: a comma list of {', '.join(CONTROLLERS)}")
    return chosen


def run_name(sample: int | None, controller: str) -> str:
    return f"nominal_{controller}" if sample is None else f"s{sample:03d}_{controller}"


class Flex2Robustness:
    options = ("samples", "seed")   # the `arm sweep` flags this study takes

    def runs(self, sets: dict) -> list[SweepRun]:
        samples = int(sets.get("samples", DEFAULT_SAMPLES))
        spread = float(sets.get("spread", DEFAULT_SPREAD))
        if samples < 1 or not spread >= 0:
            raise ValueError(f"samples={samples}, spread={spread}: need samples ≥ 1 and spread ≥ 0")
        common = {k: v for k, v in sets.items() if k not in STUDY_KEYS}
        common.setdefault("compose", True)
        plants = draw_plants(samples, int(sets.get("seed", DEFAULT_SEED)), spread, nominal(common))
        runs = []
        for sample, plant in [(None, {})] + list(enumerate(plants, start=1)):
            for controller in _controllers(sets):
                runs.append(SweepRun(run_name(sample, controller), "flex2-point",
                                     {**common, "controller": controller,
                                      **{PLANT_PREFIX + k: v for k, v in plant.items()}}))
        return runs

    def summarize(self, reports: dict, failures: dict, out_dir: Path, sets: dict | None = None) -> str:
        sets = sets or {}
        table = study_table(reports, failures, _controllers(sets), nominal(sets))
        (out_dir / "robustness.json").write_text(json.dumps(null_non_finite(table), indent=2, allow_nan=False))
        figure = plot(table, out_dir)
        return markdown(table, sets, figure)


SWEEP = Flex2Robustness()


# -- the numbers ------------------------------------------------------------------------------------------
def _exit_code(name: str, report: dict | None, failures: dict) -> int | None:
    mark = (report or {}).get("sweep_run", {})
    if mark.get("exit_code") is not None:
        return int(mark["exit_code"])
    found = re.match(r"exit (-?\d+)", failures.get(name, ""))
    if found:
        return int(found.group(1))
    return 0 if report is not None else None


CURRENTS = {"peak_current_A": "peak_abs_A", "final_current_A": "steady_A"}   # ours -> the report's


def motor_current(report: dict, which: str = "peak_abs_A") -> float:
    """The larger motor's |U| [A], at its peak or at the end (the report divides by the plant's k_t)."""
    return max(abs(v) for v in report["currents"][which])


def _parse(name: str):
    """(sample or None, controller) of a run name."""
    head, _, controller = name.partition("_")
    return (None if head == "nominal" else int(head[1:])), controller


def _row(name: str, report: dict | None, failures: dict, centre: dict) -> dict | None:
    """A run's row: its plant, whether it diverged, and (when stable) its errors and currents; None for a run
    that failed for another reason (no outcome of the plant)."""
    sample, _ = _parse(name)
    code = _exit_code(name, report, failures)
    diverged = code == EXIT_DIVERGED or (report or {}).get("sim_exit_code") == EXIT_DIVERGED
    if not diverged and (report is None or name in failures):
        return None
    settings = (report or {}).get("settings", {})
    plant = {k: float(settings.get(PLANT_PREFIX + k, centre[k])) for k in PERTURBED}
    return {"run": name, "sample": sample, "plant": plant, "diverged": diverged,
            "errors": None if diverged else {e: report["errors"][e]["signed"] for e in POSITION_ERRORS},
            **{ours: None if diverged else motor_current(report, theirs) for ours, theirs in CURRENTS.items()}}


def _statistics(cell: dict) -> None:
    """A controller's unstable fraction, the percentiles of its stable runs and its sensitivities, into cell."""
    stable = [r for r in cell["runs"] if not r["diverged"]]
    n = len(cell["runs"])
    cell["unstable"] = {"diverged": n - len(stable), "of": n, "fraction": (n - len(stable)) / n if n else math.nan}
    cell["stats"] = {e: percentiles([r["errors"][e] for r in stable]) for e in POSITION_ERRORS}
    for key in CURRENTS:
        cell["stats"][key] = percentiles([r[key] for r in stable])
    cell["sensitivity"] = sensitivity(stable)


def study_table(reports: dict, failures: dict, controllers=CONTROLLERS, centre: dict | None = None) -> dict:
    """controller -> {nominal, runs: [{sample, plant, errors, peak/final_current_A, diverged}], stats, unstable,
    failed, sensitivity}. Failed runs that did not diverge (no outcome of the plant) are counted apart."""
    centre = centre or nominal({})
    out = {}
    for controller in controllers:
        cell = {"nominal": None, "runs": [], "failed": []}
        for name in sorted(n for n in set(reports) | set(failures) if _parse(n)[1] == controller):
            row = _row(name, reports.get(name), failures, centre)
            if row is None:
                cell["failed"].append({"run": name, "reason": failures.get(name, "no report")})
            elif row["sample"] is None:
                cell["nominal"] = row
            else:
                cell["runs"].append(row)
        _statistics(cell)
        out[controller] = cell
    return out


def percentiles(values: list[float]) -> dict:
    if not values:
        return {"n": 0}
    v = np.asarray(values, dtype=float)
    return {"n": int(v.size), "min": float(v.min()), "max": float(v.max()),
            **{f"p{q}": float(np.percentile(v, q)) for q in PERCENTILES}}


def sensitivity(stable: list[dict]) -> dict:
    """{parameter: {e: Spearman ρ of the parameter with |e|}} and the ranking by the mean of the finite |ρ|
    (NaN: too few runs, or a constant column)."""
    from scipy.stats import spearmanr
    rho: dict = {}
    for name in PERTURBED:
        x = [r["plant"][name] for r in stable]
        rho[name] = {}
        for e in SENSITIVITY_ERRORS:
            y = [abs(r["errors"][e]) for r in stable]
            if len(x) < 3 or len(set(x)) < 2 or len(set(y)) < 2:
                rho[name][e] = math.nan
            else:
                rho[name][e] = float(spearmanr(x, y).statistic)
    finite = {n: [abs(v) for v in rho[n].values() if math.isfinite(v)] for n in PERTURBED}
    score = {n: float(np.mean(v)) if v else math.nan for n, v in finite.items()}
    ranking = sorted((n for n in PERTURBED if math.isfinite(score[n])), key=lambda n: -score[n])
    return {"rho": rho, "mean_abs_rho": score, "ranking": ranking}


# -- the summary ------------------------------------------------------------------------------------------
def _g(v, fmt=".4g") -> str:
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


def _introduction(sets: dict) -> list[str]:
    spread = float(sets.get("spread", DEFAULT_SPREAD))
    centre = nominal(sets)
    return ["# flex2: robustness of the three controllers to plant-model mismatch", "",
            f"Plant parameters drawn independently, log-normal around the nominal values with σ(ln) = {spread:g} "
            f"(median = nominal; 68 % of draws within ×/÷ {math.exp(spread):.3f}): "
            + ", ".join(f"{k} = {centre[k]:g}" for k in PERTURBED)
            + f". Seed {int(sets.get('seed', DEFAULT_SEED))}. The controllers keep the nominal model; the same "
            "plants meet every controller. Statistic: Table 3's, the largest signed error over the window "
            "(e = x − x̃); currents: the larger motor's |U| at its peak and at the end of the run (the peak "
            "is K·e(0) at t = 0, which no plant parameter changes).", ""]


def _unstable_line(cell: dict) -> str:
    u = cell["unstable"]
    return (f"Unstable (diverged, exit 3): {u['diverged']} of {u['of']} perturbed plants"
            + (f" ({100 * u['fraction']:.1f} %)" if u["of"] else "")
            + (f"; failed for other reasons (not counted): {', '.join(f['run'] for f in cell['failed'])}"
               if cell["failed"] else "") + ".")


def _statistics_table(controller: str, cell: dict) -> list[str]:
    """Per error and current: the nominal run's value, Table 3's, and the percentiles over the stable runs."""
    lines = ["| statistic | nominal | published (Table 3) | n | min | " + " | ".join(f"p{q}" for q in PERCENTILES)
             + " | max |", "|---" * (5 + len(PERCENTILES) + 1) + "|"]
    nom = cell["nominal"]
    for key in (*POSITION_ERRORS, *CURRENTS):
        s = cell["stats"][key]
        nominal_value = None if nom is None or nom["diverged"] else _value(nom, key)
        published = TABLE3.get(controller, {}).get(key) if key in POSITION_ERRORS else None
        lines.append(f"| {key} | {_g(nominal_value)} | {_g(published)} | {s['n']} | {_g(s.get('min'))} | "
                     + " | ".join(_g(s.get(f"p{q}")) for q in PERCENTILES) + f" | {_g(s.get('max'))} |")
    return lines


def _sensitivity_table(sens: dict) -> list[str]:
    """The parameters ranked by mean |ρ| (those without a finite ρ last, unranked), their ρ with each |e|."""
    lines = ["", "Sensitivity (Spearman ρ of the drawn value with |e|, stable runs; ranked by mean |ρ|):", "",
             "| rank | parameter | " + " | ".join(f"ρ with \\|{e}\\|" for e in SENSITIVITY_ERRORS) + " |",
             "|---" * (2 + len(SENSITIVITY_ERRORS)) + "|"]
    order = sens["ranking"] + [n for n in PERTURBED if n not in sens["ranking"]]
    for rank, name in enumerate(order, start=1):
        lines.append(f"| {rank if name in sens['ranking'] else '–'} | {name} | "
                     + " | ".join(f"{_g(sens['rho'][name][e], '+.2f')}" for e in SENSITIVITY_ERRORS) + " |")
    return lines


def markdown(table: dict, sets: dict, figure: Path | None) -> str:
    """robustness.md's text: per controller its instability, statistics and sensitivities, then the ranking
    across controllers and the figure."""
    centre = nominal(sets)
    lines = _introduction(sets)
    for controller, cell in table.items():
        lines += [f"## {controller}", "", _unstable_line(cell), "", *_diverged_lines(cell, centre),
                  *_statistics_table(controller, cell), *_sensitivity_table(cell["sensitivity"]), ""]
    ranked = _overall_ranking(table)
    if ranked:
        lines += ["Across the controllers, the parameters that matter most (mean |ρ|): "
                  + ", ".join(f"{n} ({s:.2f})" for n, s in ranked) + ".", ""]
    if figure is not None:
        lines += [f"![distributions]({figure.name})", ""]
    return "\n".join(lines)


def _diverged_lines(cell: dict, centre: dict) -> list[str]:
    """The plants that diverged, each parameter as its deviation from nominal."""
    rows = [r for r in cell["runs"] if r["diverged"]]
    return [f"- {r['run']} diverged: " + ", ".join(f"{k} {100 * (r['plant'][k] / centre[k] - 1):+.0f} %"
                                                   for k in PERTURBED) for r in rows] + ([""] if rows else [])


def _overall_ranking(table: dict) -> list[tuple[str, float]]:
    scores = {n: [c["sensitivity"]["mean_abs_rho"][n] for c in table.values()
                  if math.isfinite(c["sensitivity"]["mean_abs_rho"][n])] for n in PERTURBED}
    ranked = [(n, float(np.mean(v))) for n, v in scores.items() if v]
    return sorted(ranked, key=lambda item: -item[1])


def _value(row: dict, key: str) -> float:
    return row[key] if key in CURRENTS else row["errors"][key]


def _box_panel(ax, table: dict, key: str) -> None:
    """One quantity's box per controller over its stable runs, the nominal run a red cross."""
    controllers = list(table)
    ax.boxplot([[_value(r, key) for r in table[c]["runs"] if not r["diverged"]] for c in controllers],
               showfliers=True)
    ax.set_xticks(range(1, len(controllers) + 1), controllers)
    for i, c in enumerate(controllers, start=1):
        nom = table[c]["nominal"]
        if nom is not None and not nom["diverged"]:
            ax.plot(i, _value(nom, key), "x", color="red")
    ax.set_title(key + (" [A]" if key in CURRENTS else " [rad]"))
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.grid(True, alpha=0.3)


def plot(table: dict, out_dir: Path) -> Path | None:
    """robustness.png: box plots per controller of e1, e3, e5, e7 and the currents over the stable runs, the
    nominal run a cross; None when no run was stable."""
    if not any(any(not r["diverged"] for r in c["runs"]) for c in table.values()):
        return None
    keys = (*POSITION_ERRORS, *CURRENTS)
    fig = report_writer.figure(figsize=(3.0 * len(keys), 4))
    for ax, key in zip(fig.subplots(1, len(keys)), keys):
        _box_panel(ax, table, key)
    fig.suptitle("flex2 robustness: window statistic and motor currents over the drawn plants (x: nominal)")
    return report_writer.save_figure(fig, out_dir / "robustness.png")
