"""implementability.png: the dlqr design's window error and peak current against Ts (log axes), one column of
panels per variant (the physical first), one line per case; a run that diverged, or whose design does not
exist, is a cross at the top of its panel."""
from __future__ import annotations

from pathlib import Path

from arm_analysis import report_writer

QUANTITIES = (("max_abs_position_error", "max |e1,e3,e5,e7| over the window [rad]"),
              ("peak_current", "peak |U| over the run, max over motors [A]"))


def quantity(row: dict, name: str) -> float:
    """A stable row's value of a panel's quantity: its largest window error, or its larger motor's peak |U|."""
    return row["max_abs_position_error"] if name == "max_abs_position_error" else max(row["U_peak"])


def _draw_case(ax, name: str, rows: list[dict], q: str) -> dict:
    """One case's line (its stable rows) and crosses (the others) on a panel: the line's data."""
    stable = [r for r in rows if not r["diverged"]]
    line, = ax.plot([r["Ts"] for r in stable], [quantity(r, q) for r in stable], "o-", label=name)
    bad = [r["Ts"] for r in rows if r["diverged"]]
    if bad:   # x in data, y in axes coordinates: at the top of the panel
        ax.plot(bad, [0.97] * len(bad), "x", color=line.get_color(), transform=ax.get_xaxis_transform())
    return {"Ts": [float(v) for v in line.get_xdata()], "y": [float(v) for v in line.get_ydata()]}


def _panel(ax, result: dict, variant: str, q: str, label: str, bottom: bool) -> dict:
    panel = {entry["case"]["name"]: _draw_case(ax, entry["case"]["name"], entry["variants"][variant]["dlqr"], q)
             for entry in result["cases"]}
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.set_ylabel(label)
    ax.set_title(f"dlqr, zoh, pd_ff + physical ff — {variant} variant")
    if bottom:
        ax.set_xlabel("Ts [s]")
    ax.legend(fontsize=7)
    return panel


def plot(result: dict, path: Path) -> dict:
    """Draw the figure into `path`; return the data behind every line (panel "quantity/variant" → case →
    {Ts, y}), taken from the drawn lines."""
    variants = sorted(result["variants"], key=lambda v: v != "physical")   # the engineering variant first
    fig = report_writer.figure(figsize=(6 * len(variants), 7.5))
    axes = fig.subplots(2, len(variants), sharex=True, squeeze=False)
    data = {}
    for j, variant in enumerate(variants):
        for i, (q, label) in enumerate(QUANTITIES):
            data[f"{q}/{variant}"] = _panel(axes[i][j], result, variant, q, label, bottom=i == 1)
    fig.text(0.01, 0.005, "x = diverged or no design exists (drawn at the top of the panel)", fontsize=7)
    report_writer.save_figure(fig, path)
    return data
