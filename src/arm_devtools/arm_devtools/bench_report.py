"""`arm bench`'s figures as the terminal shows them (without --json)."""
from __future__ import annotations


def layout_lines(r: dict) -> list[str]:
    """Each layout's steps/s against its ceiling, the composed run against its bound, the numpy floor."""
    lines = [f"  {'layout':12s} {'steps/s':>8s} {'ceiling':>8s} {'ratio':>6s}   runs / ceiling runs"]
    for layout, f in r["layouts"].items():
        lines.append(f"  {layout:12s} {f['steps_per_s']:8.0f} {f['ceiling_steps_per_s']:8.0f} {f['ratio']:6.2f}   "
                     f"{[round(v) for v in f['runs']]} / {[round(v) for v in f['ceiling_runs']]}")
    c = r["layouts"]["composed"]
    lines += [f"  composed against its bound (middleware + numerics a step): {c['bound_steps_per_s']:.0f} steps/s, "
              f"ratio {c['ratio_to_bound']:.2f}",
              f"  numpy floor (no middleware):      {r['floor_steps_per_s']:8.0f} steps/s "
              f"({r['floor_over_composed']:.2f}x composed)",
              f"  identical reports (every layout): {r['identical_reports']}"]
    for layout, f in r["layouts"].items():
        lines += [f"  {layout}: peak RSS [MB] {f['peak_rss_mb']}",
                  f"  {layout}: CPU per step [µs] {f['cpu_us_per_step']}"]
    return lines + [f"  analysis of the distributed recording: {r['analysis']['wall_s']} s, "
                    f"{r['analysis']['peak_rss_mb']} MB"]


def realtime_lines(r: dict) -> list[str]:
    """Each real-time run's counts and timing, then the machine's own floor and what it refused."""
    lines = []
    for layout, f in r["realtime"].items():
        if "error" in f:
            lines.append(f"  real time, {layout}: the run ended {f['exit_code']} without a report: {f['error']}")
            continue
        lines.append(f"  real time at Ts = {f['Ts']:g} s, {layout}: {f['steps']} steps, on time {f['on_time']}, late "
                     f"{f['late']}, too late {f['too_late']}, lost {f['lost']}; period mean "
                     f"{f['period_mean_ms']:.4f} ms, tick jitter p99 {f['jitter_p99_ms']:.4f} ms "
                     f"(exit {f['exit_code']})")
    for name, f in r["realtime_floor"].items():
        if name == "refused":
            continue
        counts = ", ".join(f"{n} later than {k}" for k, n in f["later_than"].items())
        lines.append(f"  the machine's floor, an empty 1 kHz loop {name}: woken late by p50 {f['late_ms']['p50']:.3f}, "
                     f"p99 {f['late_ms']['p99']:.3f}, max {f['late_ms']['max']:.3f} ms; {counts} (of {f['ticks']} "
                     "ticks)")
    return lines + [f"  the machine refused: {sentence}" for sentence in r["realtime_floor"].get("refused", [])]


def run_name(r: dict) -> str:
    """The scenario, its settings given and its controller: `panda-move (urdf=panda-elastic) lqr`."""
    sets = f" ({', '.join(f'{k}={v}' for k, v in r['sets'].items())})" if r["sets"] else ""
    return f"{r['scenario']}{sets} {r['controller'] or 'its own controller'}"


def report_lines(r: dict) -> list[str]:
    """The whole report: what was measured, then the layouts' and the real-time figures."""
    head = (f"{run_name(r)}, {r['duration_s']:g} s, Ts = {1e3 * r['Ts']:g} ms, {r['shape']['command']} mode, "
            f"{r['repeat']} run(s) each; ceilings: the middleware alone, {r['ceiling_seconds']:g} s each")
    return [head] + layout_lines(r) + realtime_lines(r)
