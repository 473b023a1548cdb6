"""`arm sweep flex2-drive`: what the ideal-current assumption hides, on Table 3's point-to-point case.

Two families of runs, each compared with the ideal run of its controller:
- `table3_*`: Table 3 itself. The published model and gains, pd, pd_ff and pid_ff, as a sampled loop at
  Ts = 10⁻⁴ s (zoh; it gives policy mode's errors within 0.1 %), with the ideal current source and with a
  generous drive (V_s = 10⁹ V, PWM 200 kHz, current-loop bandwidth 50 kHz: the published gains ask
  for ~10⁶ A). pd_ff also runs with the default drive (300 V, 20 kHz, 1 kHz).
- `pd_*`, `pd_ff_*`: the sampled design a real drive can execute (`gains=dlqr`, Ts = 1 ms, `physical`
  model): ideal, generous, and for pd_ff the default, a low (30 V) and a starved (15 V) supply, and the
  switching (PWM) model. pid_ff is left out: the published K_i destabilises the dlqr K.
Settings (`--set`) pass to every run.
"""
from __future__ import annotations

from pathlib import Path

from arm_analysis import report_writer
from arm_flex2.analysis import POSITION_ERRORS, load_recording
from arm_analysis.study import SweepRun

GENEROUS_V = 1e9
LOW_V = 30.0        # holds the load (≈ 22 V at rest), saturates in the transient
STARVED_V = 15.0    # cannot hold the load against gravity
SAMPLED = {"command": "zoh", "gains": "dlqr", "variant": "physical", "feedforward": "physical", "Ts": 0.001,
           "compose": True}
TABLE3 = {"command": "zoh", "Ts": 1e-4, "compose": True}
FAST_LOOP = {"pwm_hz": 2e5, "bandwidth_hz": 5e4}
DRIVES = {   # name -> the driver settings of a run
    "ideal": {"mode": "ideal"},
    "generous": {"mode": "electrical", "V_s": GENEROUS_V},
    "default": {"mode": "electrical"},
    "low": {"mode": "electrical", "V_s": LOW_V},
    "starved": {"mode": "electrical", "V_s": STARVED_V},
    "switching": {"mode": "switching"},
}
# family prefix -> (base settings, {controller: drives}, extra settings of the generous drive)
FAMILIES = {
    "table3_": (TABLE3, {"pd": ("ideal", "generous"), "pd_ff": ("ideal", "generous", "default"),
                         "pid_ff": ("ideal", "generous")}, FAST_LOOP),
    "": (SAMPLED, {"pd": ("ideal", "generous"), "pd_ff": tuple(DRIVES)}, {}),
}


def run_name(controller: str, drive: str) -> str:
    return f"{controller}_{drive}"


class Flex2DriveStudy:
    def runs(self, sets: dict) -> list[SweepRun]:
        runs = []
        for prefix, (base, controllers, generous_extra) in FAMILIES.items():
            for controller, drives in controllers.items():
                for drive in drives:
                    extra = generous_extra if drive == "generous" else {}
                    runs.append(SweepRun(run_name(prefix + controller, drive), "flex2-point",
                                         {**base, **DRIVES[drive], **extra, "controller": controller, **sets}))
        return runs

    def summarize(self, reports: dict, failures: dict, out_dir: Path) -> str:
        rows = comparison_rows(reports)
        table3 = [r for r in rows if r["run"].startswith("table3_")]
        sampled = [r for r in rows if not r["run"].startswith("table3_")]
        lines = ["# flex2: the electrical drive against the ideal current source", "",
                 "Window errors are Table 3's statistic (largest signed error over [15, 20] s); Δ is the relative "
                 "difference from the ideal run of the same controller.", "",
                 "## Table 3: published model and gains, zoh at Ts = 1e-4 s", "",
                 f"Generous drive: V_s = {GENEROUS_V:g} V, PWM {FAST_LOOP['pwm_hz']:g} Hz, bandwidth "
                 f"{FAST_LOOP['bandwidth_hz']:g} Hz; default drive: 300 V, 20 kHz, 1 kHz. The last column is ours "
                 "against the published Table 3 (largest |relative difference| of e1, e3, e5, e7).", "",
                 comparison_table(table3, published=True), "",
                 "## The sampled design a drive can execute: dlqr, Ts = 1 ms, physical model", "",
                 f"Supplies: generous {GENEROUS_V:g} V, default 300 V, low {LOW_V:g} V, starved {STARVED_V:g} V.",
                 "", comparison_table(sampled), ""]
        for family, label in ((table3, "Table 3"), (sampled, "the sampled design")):
            generous = [r for r in family if r["drive"] == "generous"]
            if generous:
                worst = max(abs(d) for r in generous for d in r["window_diff_pct"].values())
                lines += [f"Generous drive against ideal, {label}: the largest |Δ| of any window error is "
                          f"{worst:.3g} %.", ""]
        figure = plot_comparison(out_dir, [n for n in (run_name("pd_ff", d) for d in DRIVES) if n in reports])
        if figure:
            lines += [f"![position errors]({figure.name})", ""]
        for name, problem in failures.items():
            said = reports.get(name, {}).get("sim_message") or (problem.splitlines()[0] if problem else "")
            lines.append(f"- **{name} failed**: {said}")
        return "\n".join(lines)


def comparison_rows(reports: dict) -> list[dict]:
    rows = []
    for name, rep in sorted(reports.items()):
        controller, drive = name.rsplit("_", 1)
        ideal = reports.get(run_name(controller, "ideal"))
        window = {e: rep["errors"][e]["signed"] for e in POSITION_ERRORS}
        diff = {e: (100 * (window[e] - ideal["errors"][e]["signed"]) / abs(ideal["errors"][e]["signed"])
                    if ideal and ideal["errors"][e]["signed"] else float("nan")) for e in POSITION_ERRORS}
        d = rep.get("drive")
        rows.append({"run": name, "controller": controller, "drive": drive, "window": window,
                     "window_diff_pct": diff, "peak_e1": rep["whole_run"]["peak_abs"]["e1"],
                     "rms_e1": rep["whole_run"]["rms"]["e1"],
                     "peak_current_A": rep["currents"]["peak_abs_A"],
                     "tracking_rms_A": d["tracking_error_rms_A"] if d else None,
                     "v_saturated_s": d["voltage_saturated_s"] if d else None,
                     "energy_drawn_J": d["energy_drawn_J"] if d else None,
                     "published_diff_pct": (100 * max(abs(rep["published"][e]["relative_difference"])
                                                      for e in POSITION_ERRORS if e in rep["published"])
                                            if rep.get("published") else None),
                     "exit_code": rep.get("sim_exit_code")})
    return rows


def _pair(values, fmt=".3g") -> str:
    return "–" if values is None else " / ".join(format(v, fmt) for v in values)


def comparison_table(rows: list[dict], published: bool = False) -> str:
    head = ("| run | " + " | ".join(POSITION_ERRORS) + " | Δ vs ideal [%] | peak abs e1 | RMS e1 | peak current [A] "
            "| current tracking RMS [A] | at V_s [s] | energy drawn [J] |" + (" vs published [%] |" if published else ""))
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        diff = " / ".join(f"{v:+.2g}" for v in r["window_diff_pct"].values()) if r["drive"] != "ideal" else "–"
        out.append(f"| {r['run']} | " + " | ".join(f"{v:.6g}" for v in r["window"].values())
                   + f" | {diff} | {r['peak_e1']:.4g} | {r['rms_e1']:.4g} | {_pair(r['peak_current_A'])} "
                   f"| {_pair(r['tracking_rms_A'])} | {_pair(r['v_saturated_s'])} | {_pair(r['energy_drawn_J'])} |"
                   + (f" {'–' if r['published_diff_pct'] is None else format(r['published_diff_pct'], '.3g')} |"
                      if published else ""))
    return "\n".join(out)


def plot_comparison(out_dir: Path, names: list[str]) -> Path | None:
    """e1 and e3 of the pd_ff runs over time, one curve per drive."""
    if not names:
        return None
    fig = report_writer.figure(figsize=(8, 6))
    axes = fig.subplots(2, 1, sharex=True)
    for name in names:
        rec = load_recording(out_dir / name)
        for ax, col in zip(axes, (0, 2)):
            ax.plot(rec.t, rec.errors[:, col], label=name)
    for ax, label in zip(axes, ("e1 [rad]", "e3 [rad]")):
        ax.set_ylabel(label)
        report_writer.symlog(ax, "x", 0.1)
        ax.grid(True, alpha=0.3)
        report_writer.legend_beside(ax)
    axes[0].set_title("pd_ff: position errors, ideal current source against the electrical drive")
    axes[1].set_xlabel("t [s]")
    return report_writer.save_figure(fig, out_dir / "drive_comparison.png")


SWEEP = Flex2DriveStudy()
__all__ = ["SWEEP", "comparison_rows", "comparison_table", "run_name", "DRIVES", "FAMILIES"]
