"""`arm sweep flex2-drive`: what the ideal-current assumption hides, on Table 3's point-to-point case.

The published gains need a current source of ~10⁶ A and megahertz bandwidth (docs/flex2-model.md), which no
drive provides; the study therefore runs the sampled design a drive can execute (`gains=dlqr`, `command=zoh`,
Ts = 1 ms) on the `physical` model, for pd and pd_ff (the published K_i destabilises the dlqr K, so
pid_ff has no sampled counterpart here):
  ideal         the source's assumption: the commanded current reaches the motor;
  generous      the electrical drive with a supply that never limits (V_s = 1e9 V): only the current loop's
                own dynamics remain; its steady-state errors must equal the ideal ones;
and, for pd_ff, the drive at the default supply, a low supply, and the switching (PWM) model.
Every run is compared with the ideal run of its controller. Settings (`--set`) pass to every run.
"""
from __future__ import annotations

from pathlib import Path

from arm_bringup.flex2_analysis import POSITION_ERRORS
from arm_bringup.sweep import SweepRun

CONTROLLERS = ("pd", "pd_ff")
BASE = {"command": "zoh", "gains": "dlqr", "variant": "physical", "feedforward": "physical", "Ts": 0.001,
        "compose": True}
GENEROUS_V = 1e9
LOW_V = 30.0        # holds the load (≈ 22 V at rest), saturates in the transient
STARVED_V = 15.0    # cannot hold the load against gravity
DRIVES = {   # name -> the driver settings of a run
    "ideal": {"mode": "ideal"},
    "generous": {"mode": "electrical", "V_s": GENEROUS_V},
    "default": {"mode": "electrical"},
    "low": {"mode": "electrical", "V_s": LOW_V},
    "starved": {"mode": "electrical", "V_s": STARVED_V},
    "switching": {"mode": "switching"},
}
PD_FF_ONLY = ("default", "low", "starved", "switching")


def run_name(controller: str, drive: str) -> str:
    return f"{controller}_{drive}"


class Flex2DriveStudy:
    def runs(self, sets: dict) -> list[SweepRun]:
        runs = []
        for controller in CONTROLLERS:
            for drive, settings in DRIVES.items():
                if drive in PD_FF_ONLY and controller != "pd_ff":
                    continue
                runs.append(SweepRun(run_name(controller, drive), "flex2-point",
                                     {**BASE, **settings, "controller": controller, **sets}))
        return runs

    def summarize(self, reports: dict, failures: dict, out_dir: Path) -> str:
        rows = comparison_rows(reports)
        lines = ["# flex2: the electrical drive against the ideal current source (Table 3's case)", "",
                 "Sampled design a drive can execute: gains=dlqr, command=zoh, Ts = 1 ms, physical model "
                 f"(pid_ff is left out: the published K_i destabilises the dlqr K). Supplies: generous "
                 f"{GENEROUS_V:g} V, default 300 V, low {LOW_V:g} V, starved {STARVED_V:g} V. "
                 "Window errors are Table 3's statistic (largest signed error over [15, 20] s); Δ is the "
                 "relative difference from the ideal run of the same controller.", "",
                 comparison_table(rows), ""]
        generous = [r for r in rows if r["drive"] == "generous"]
        if generous:
            worst = max(abs(d) for r in generous for d in r["window_diff_pct"].values())
            lines += [f"Generous supply (V_s = {GENEROUS_V:g} V) against ideal: the largest |Δ| of any window "
                      f"error is {worst:.3g} %.", ""]
        figure = plot_comparison(out_dir, [n for n in (run_name("pd_ff", d) for d in DRIVES) if n in reports])
        if figure:
            lines += [f"![position errors]({figure.name})", ""]
        for name, problem in failures.items():
            lines.append(f"- **{name} failed**: {problem.splitlines()[0] if problem else ''}")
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
                     "exit_code": rep.get("sim_exit_code")})
    return rows


def _pair(values, fmt=".3g") -> str:
    return "–" if values is None else " / ".join(format(v, fmt) for v in values)


def comparison_table(rows: list[dict]) -> str:
    head = ("| run | " + " | ".join(POSITION_ERRORS) + " | Δ vs ideal [%] | peak abs e1 | RMS e1 | peak current [A] "
            "| current tracking RMS [A] | at V_s [s] | energy drawn [J] |")
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        diff = " / ".join(f"{v:+.2g}" for v in r["window_diff_pct"].values()) if r["drive"] != "ideal" else "–"
        out.append(f"| {r['run']} | " + " | ".join(f"{v:.6g}" for v in r["window"].values())
                   + f" | {diff} | {r['peak_e1']:.4g} | {r['rms_e1']:.4g} | {_pair(r['peak_current_A'])} "
                   f"| {_pair(r['tracking_rms_A'])} | {_pair(r['v_saturated_s'])} | {_pair(r['energy_drawn_J'])} |")
    return "\n".join(out)


def plot_comparison(out_dir: Path, names: list[str]) -> Path | None:
    """e1 and e3 of the pd_ff runs over time, one curve per drive."""
    from arm_bringup.flex2_analysis import load_recording
    if not names:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for name in names:
        rec = load_recording(out_dir / name)
        for ax, col in zip(axes, (0, 2)):
            ax.plot(rec.t, rec.errors[:, col], label=name)
    for ax, label in zip(axes, ("e1 [rad]", "e3 [rad]")):
        ax.set_ylabel(label)
        ax.set_xscale("symlog", linthresh=0.1)
        ax.grid(True, alpha=0.3)
        ax.legend()
    axes[0].set_title("pd_ff: position errors, ideal current source against the electrical drive")
    axes[1].set_xlabel("t [s]")
    path = out_dir / "drive_comparison.png"
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


SWEEP = Flex2DriveStudy()
__all__ = ["SWEEP", "comparison_rows", "comparison_table", "run_name", "DRIVES"]
