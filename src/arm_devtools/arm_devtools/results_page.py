"""docs/results.md: every measured figure of the project, written from the JSON files the benchmarks write.

    python benchmarks/measure_results.py [--only GROUP,...] [--quick]   # measures, writes docs/results/*.json
    python -m arm_devtools.results_page [--results docs/results] [--out docs/results.md] [--no-plots] [--check]

Each JSON file is one group of measurements, {"name", "conditions", "data"}; its conditions (the date, the
commit, the machine's cores and CPU, the load average before and after, the command) are written beside its
figures, because on a shared machine the load moves the figures more than code changes do. The plots (PNG, in
the results folder) are drawn where a person would rather look than read. The page is never edited by hand:
`--check` exits 1 when it is not what the JSON gives (a test runs it).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

COMMAND = "python -m arm_devtools.results_page"
MEASURE = "python benchmarks/measure_results.py"
# The groups in the page's order; a file of another name is listed at the end with its raw figures.
ORDER = ("reproduction", "bench", "middleware", "realtime", "fault-matrix", "suite", "play-memory", "mutation")


# -- what the benchmarks call -----------------------------------------------------------------------------
def machine() -> dict:
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cores": os.cpu_count(), "cpu": model}


def load() -> list[float]:
    return [round(v, 2) for v in os.getloadavg()]


def commit(root: Path) -> str:
    out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=root)
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                           text=True, cwd=root).stdout.strip()
    return (out.stdout.strip() or "unknown") + (" (with uncommitted changes)" if dirty else "")


def start(command: str, root: Path) -> dict:
    """The conditions of a measurement about to start: date, commit, machine, load, command."""
    return {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "commit": commit(root),
            "machine": machine(), "load_before": load(), "command": command}


def write_result(folder: Path, name: str, conditions: dict, data) -> Path:
    """docs/results/<name>.json: the conditions (the load after added now) and the figures, strict JSON."""
    from arm_analysis.report_writer import null_non_finite
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.json"
    record = {"name": name, "conditions": {**conditions, "load_after": load()}, "data": data}
    path.write_text(json.dumps(null_non_finite(record), indent=1, allow_nan=False, default=str) + "\n")
    return path


# -- the page ---------------------------------------------------------------------------------------------
def _n(v, digits: int = 0) -> str:
    if v is None:
        return "–"
    return f"{v:,.{digits}f}".replace(",", " ")


def _g(v, fmt: str = ".4g") -> str:
    return "–" if v is None else format(v, fmt)


def was_loaded(c: dict) -> bool:
    """More runnable processes than cores (the 1-minute load average) before or after the measurement."""
    return max(c["load_before"][0], (c.get("load_after") or [0])[0]) > c["machine"]["cores"]


def conditions_line(c: dict) -> str:
    cores, cpu = c["machine"]["cores"], c["machine"]["cpu"]
    before, after = c["load_before"], c.get("load_after", [])
    loaded = was_loaded(c)
    return (f"Measured {c['date']} at commit `{c['commit']}` on {cores} cores ({cpu}); load average (1, 5, 15 min) "
            f"{before} before, {after} after ({'loaded: more runnable processes than cores' if loaded else 'quiet'}); "
            f"`{c['command']}`.")


def reproduction(d: dict) -> list[str]:
    lines = ["Deterministic (lockstep): these numbers do not depend on the machine, only on the code.", ""]
    if d.get("flex2"):
        lines += ["### flex2, Table 3 (point case; largest signed error over [15, 20] s, e = x − x̃)", "",
                  "| controller | layout | e1 ours / published | e3 | e5 | e7 |", "|---|---|---|---|---|---|"]
        for run in d["flex2"]:
            cells = [f"{_g(run['errors'][e]['ours'], '.6g')} / {_g(run['errors'][e]['published'], '.4g')}"
                     for e in ("e1", "e3", "e5", "e7")]
            lines.append(f"| {run['controller']} | {run['layout']} | " + " | ".join(cells) + " |")
        lines += ["", "Why pid_ff's e5 and e7 differ from the table: "
                  "[flex2-model.md](flex2-model.md#pid_ffs-e5-every-reading-of-the-integral-action-tried).", ""]
    if d.get("rrr"):
        lines += ["### rrr, Table 4 (planned torques, published mass matrix: E [N·m] / max \\|τ1\\| / \\|τ2\\| / \\|τ3\\| [N·m])",
                  "", "| case | ours | published |", "|---|---|---|"]
        for run in d["rrr"]:
            fmt = lambda v: " / ".join(_g(x, ".2f") for x in v)
            lines.append(f"| {run['case']} | {fmt(run['ours'])} | {fmt(run['published'])} |")
        lines.append("")
    if d.get("rpp"):
        lines += ["### rpp, the step of every joint (overshoot per joint)", "",
                  "| controller | overshoot joints 1 / 2 / 3 | peak effort [N·m / N / N] |", "|---|---|---|"]
        for run in d["rpp"]:
            lines.append(f"| {run['controller']} | {' / '.join(_g(v, '.1f') + ' %' for v in run['overshoot_pct'])} | "
                         f"{' / '.join(_g(v, '.3g') for v in run['peak_effort'])} |")
        lines.append("")
    if d.get("flex1"):
        s = d["flex1"]
        lines += ["### flex1, the step to 1 rad", "",
                  "| overshoot | rise 10–90 % | settling 2 % | final error | peak current | final current / i* |",
                  "|---|---|---|---|---|---|",
                  f"| {_g(s['overshoot_pct'], '.4f')} % | {_g(s['rise_s'], '.3f')} s | {_g(s['settling_s'], '.3f')} s | "
                  f"{_g(s['final_error_rad'], '.2g')} rad | {_g(s['peak_current_a'], '.4g')} A | "
                  f"{_g(s['final_current_a'], '.4g')} / {_g(s['i_star_a'], '.4g')} A |", ""]
    return lines


def bench(d: dict) -> list[str]:
    o = d.get("options", {})
    lines = [f"`arm bench`: flex2-point {d.get('controller', 'pd_ff')}, {_g(d.get('duration_s'), 'g')} s simulated at "
             f"Ts = 1 ms, policy, {d.get('repeat', 1)} run(s) per layout; each layout's ceiling is the middleware "
             f"alone in the same processes ({_g(d.get('ceiling_seconds'), 'g')} s each).", "",
             "| loop | steps/s | ceiling (no computation) | ratio | peak RSS [MB] | CPU per step [µs] |",
             "|---|---|---|---|---|---|"]
    for layout, f in d["layouts"].items():
        lines.append(f"| {layout} | {_n(f['steps_per_s'])} | {_n(f.get('ceiling_steps_per_s'))} | "
                     f"{_g(f.get('ratio'), '.2f')} | {_g(max(f['peak_rss_mb'].values()), '.0f')} (largest process) | "
                     f"{_n(sum(f['cpu_us_per_step'].values()))} (all processes) |")
    lines += [f"| numpy floor (the twin, no middleware) | {_n(d['floor_steps_per_s'])} | | | | |", "",
              f"Reports identical in every layout: {d['identical_reports']}. The analysis of the distributed "
              f"recording: {d['analysis']['wall_s']} s, {d['analysis']['peak_rss_mb']} MB.", ""]
    if d.get("realtime"):
        lines += [f"Real time at Ts = 1 ms (`clock=realtime`, zoh, dlqr, physical model, every real-time measure on; "
                  f"{_g(o.get('realtime_seconds', 20), 'g')} s):", "",
                  "| layout | steps | on time / late / too late / lost | period mean [ms] | tick jitter p99 [ms] |",
                  "|---|---|---|---|---|"]
        for layout, f in d["realtime"].items():
            if "error" in f or "steps" not in f:
                lines.append(f"| {layout} | the run ended {f.get('exit_code')} without a report | | | |")
                continue
            lines.append(f"| {layout} | {f['steps']} | {f['on_time']} / {f['late']} / {f['too_late']} / {f['lost']} | "
                         f"{_g(f['period_mean_ms'], '.4f')} | {_g(f['jitter_p99_ms'], '.3f')} |")
        lines.append("")
    floor = d.get("realtime_floor") or {}
    loops = {k: v for k, v in floor.items() if k != "refused"}
    if loops:
        lines += ["The machine's real-time floor (an empty 1 kHz loop on the sim's own clock thread; "
                  "`python -m arm_devtools.realtime_floor`):", "",
                  "| loop | ticks | woken late p50 / p99 / max [ms] | ticks later than 0.25 / 0.5 / 1 Ts |",
                  "|---|---|---|---|"]
        for name, f in loops.items():
            later = " / ".join(str(v) for v in f["later_than"].values())
            lines.append(f"| {name} | {f['ticks']} | {_g(f['late_ms']['p50'], '.3f')} / {_g(f['late_ms']['p99'], '.3f')} / "
                         f"{_g(f['late_ms']['max'], '.3f')} | {later} |")
        lines.append("")
        for sentence in floor.get("refused", []):
            lines.append(f"- refused by the machine: {sentence}")
        if floor.get("refused"):
            lines.append("")
    lines += ["![steps/s per layout against its ceiling](results/bench.png)", ""]
    return lines


def middleware(d: dict) -> list[str]:
    lines = ["`python -m arm_devtools.middleware_floor`: our topology with every computation taken out (the same "
             "processes, topics, QoS, message sizes and executor loop; each node answers with pre-encoded bytes).",
             "", "| topology | steps/s |", "|---|---|"]
    lines += [f"| {v['variant']} | {_n(v['steps_per_s'])} |" for v in d["variants"]]
    return lines + [""]


def realtime(d: dict) -> list[str]:
    lines = ["`arm run flex2-point --set clock=realtime --set command=zoh --set gains=dlqr --set variant=physical "
             "--set feedforward=physical` (distributed, the default measures):", "",
             "| Ts | duration | on time / late / too late / lost | latency median, p99 | period mean, std | "
             "sim time / wall |", "|---|---|---|---|---|---|"]
    for run in d["runs"]:
        if "fractions" not in run:
            lines.append(f"| {run['Ts_ms']:g} ms | {run['duration_s']:g} s | the run ended {run['exit_code']} without a "
                         f"timing record ({run.get('stack', '')}) | | | |")
            continue
        f = run["fractions"]
        lines.append(f"| {run['Ts_ms']:g} ms | {run['duration_s']:g} s | "
                     f"{' / '.join(f'{100 * f[c]:.1f}' for c in ('on_time', 'late', 'too_late', 'lost'))} % | "
                     f"{1e3 * run['latency_s']['median']:.2f} ms, {1e3 * run['latency_s']['p99']:.2f} ms | "
                     f"{1e3 * run['period_s']['mean']:.3f} ms, {1e3 * run['period_s']['std']:.2f} ms | "
                     f"{run['realtime_factor']:.2f} |")
    lines += ["", "On time ≤ 0.2·Ts < late ≤ Ts < too late; lost: never arrived ([running.md](running.md#clocks)).", ""]
    return lines


def fault_matrix(d: dict) -> list[str]:
    rows = d["rows"]
    failed = [r for r in rows if r.get("result") != "passed"]
    lines = [f"`python benchmarks/fault_matrix.py` ({d.get('selection', 'the CI rows')}): {len(rows)} rows, each run "
             f"over the real processes and checked as its test checks it; {len(rows) - len(failed)} passed"
             + (f", {len(failed)} did not" if failed else "") + ". \"detected\" runs from the signal to the moment the "
             "launcher knew how the run ends, \"ended\" to `arm run`'s exit, its analysis included. What each row "
             "must do: [fault-matrix.md](fault-matrix.md).", "",
             "| system | node | phase | signal | exit | detected [s] | ended [s] | result |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['system']} | {r['node']} | {r['phase']} | {r['signal']} | {_g(r.get('code'), 'd')} | "
                     f"{_g(r.get('detected_s'), '.2f')} | {_g(r.get('ended_s'), '.1f')} | "
                     f"{r['result']}{': ' + r['said'] if r.get('said') and r['result'] != 'passed' else ''} |")
    return lines + ["", "![detection time per phase and signal](results/fault-matrix.png)", ""]


def suite(d: dict) -> list[str]:
    return [f"`./arm test` (what CI runs): {d['wall_s'] / 60:.1f} min wall, exit {d['exit_code']}; pytest: "
            f"{d['pytest']}.", ""]


def mutation(d: dict) -> list[str]:
    scores = d["scores"]
    reached = [m for m, s in scores.items() if s["total"] and s["killed"] >= 0.9 * s["total"]]
    lines = [f"`arm test --mutation --record`: each ROS-free module's mutants against its own mirrored tests "
             f"([testing.md](testing.md#mutation-testing)). {len(scores)} of the {d['modules_with_tests']} modules "
             f"measured, {len(reached)} of them at 90 % or more; each at the commit it was measured at (a module "
             "changed since may score otherwise).", "",
             "| module | killed / run | score | survived | not run | measured |", "|---|---|---|---|---|---|"]
    for module, s in scores.items():
        score = f"{100 * s['killed'] / s['total']:.1f} %" if s["total"] else "–"
        lines.append(f"| `{module}` | {s['killed']} / {s['total']} | {score} | {s['survived']} | {s['untested']} | "
                     f"{s['date']}, `{s['commit']}` |")
    return lines + [""]


def soak(d: dict) -> list[str]:
    """A soak (benchmarks/soak.py): the run, each process's memory from a third of the run to its end, the
    analysis's time and peak memory, and the plot of memory and bag size over the run."""
    steps = d["duration_s"] * 1000 / d["run_wall_s"] if d["run_wall_s"] else None
    a = d["analysis"]
    lines = [f"flex2-point, {d['layout']}, lockstep: {_n(d['duration_s'])} s of simulated time in {_n(d['run_wall_s'])} s "
             f"of wall time ({_n(steps)} steps/s at Ts = 1 ms), exit {d['exit_code']}; the bag {_n(d['bag_mb'], 1)} MB "
             f"in {d['bag_files']} file(s)" + (f" ({', '.join(d['settings'])})" if d["settings"] else "") + ". "
             "Resident memory (VmRSS) sampled every few wall seconds; growth is from the first sample past a third "
             "of the run (start-up over) to the last.", "",
             "| process | at a third [MB] | at the end [MB] | growth [MB] |", "|---|---|---|---|"]
    for name, (settled, last) in d["growth_mb"].items():
        lines.append(f"| {name} | {settled:.1f} | {last:.1f} | {last - settled:+.1f} |")
    lines += ["", f"`arm analyze` of the bag afterwards: exit {a['exit_code']}, {_g(a['wall_s'], '.1f')} s, peak "
              f"resident memory {_g(a['peak_rss_mb'], '.0f')} MB (the kernel's account of that process).", "",
              f"![memory and bag size over the run](results/{soak_name(d['duration_s'])}.png)", ""]
    return lines


def play_memory(d: dict) -> list[str]:
    """benchmarks/play_memory.py: each recording's size and `arm play`'s peak memory on it."""
    lines = ["`arm play` at full speed (`--rate 1e6`, no wait for readers), stopped after a bound of wall time; its peak "
             "resident memory by the kernel's account. The recording is read as a stream: its memory does not "
             "follow the recording's size.", "",
             "| recording | size [MB] | messages | simulated [s] | played | peak memory [MB] |",
             "|---|---|---|---|---|---|"]
    for p in d["plays"]:
        played = "to the end" if p["played_to_the_end"] else f"{p['wall_s']:g} s of it"
        lines.append(f"| `{Path(p['bag']).name}` | {p['bag_mb']:g} | {_n(p['messages'])} | {p['simulated_s']:g} | "
                     f"{played} | {p['peak_rss_mb']:g} |")
    return lines + [""]


TITLES = {"reproduction": "The published numbers, through the stack", "bench": "Lockstep speed and 1 kHz real time",
          "middleware": "The middleware's ceiling", "realtime": "Real time at 5 ms and 1 ms, distributed",
          "fault-matrix": "The fault matrix's detection times", "suite": "The test suite's time",
          "mutation": "Mutation scores", "play-memory": "Replay's memory against the recording's length"}
RENDER = {"reproduction": reproduction, "bench": bench, "middleware": middleware, "realtime": realtime,
          "fault-matrix": fault_matrix, "suite": suite, "mutation": mutation, "play-memory": play_memory}


def soak_name(duration_s: float) -> str:
    """The group benchmarks/soak.py --record writes for a soak of `duration_s` simulated seconds."""
    return f"soak-{duration_s:g}s"


def renderer(name: str):
    """The function that writes a group's section; None shows its figures raw."""
    return soak if name.startswith("soak-") else RENDER.get(name)


def title(name: str) -> str:
    if name.startswith("soak-"):
        return f"A soak of {name.removeprefix('soak-').removesuffix('s')} s of simulated time"
    return TITLES.get(name, name)


def read(folder: Path) -> dict[str, dict]:
    found = {json.loads(p.read_text())["name"]: json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))}
    return {name: found[name] for name in [*[n for n in ORDER if n in found], *sorted(set(found) - set(ORDER))]}


def render(folder: Path) -> str:
    results = read(folder)
    lines = ["# Results", "",
             f"Every figure the project has measured, with the conditions it was measured in. Written by `{COMMAND}` "
             f"from the JSON files in `results/`, which `{MEASURE}` writes; never edited by hand. Run both to measure "
             "your own machine. Figures of speed are medians of few runs on the machine named: on a shared machine "
             "the load moves them more than code changes do, so compare them as ratios within one measurement (each "
             "layout against its own ceiling, measured beside it), not across measurements.", ""]
    if not results:
        return "\n".join(lines + ["Nothing measured yet: run `" + MEASURE + "`.", ""])
    lines += ["| measurement | date | commit | machine | load before → after |", "|---|---|---|---|---|"]
    for name, r in results.items():
        c = r["conditions"]
        lines.append(f"| [{title(name)}](#{_anchor(title(name))}) | {c['date']} | `{c['commit']}` | "
                     f"{c['machine']['cores']} cores, {c['machine']['cpu']} | {c['load_before'][0]:g} → "
                     f"{c.get('load_after', [float('nan')])[0]:g}"
                     f"{' (loaded)' if was_loaded(c) else ''} |")
    lines.append("")
    for name, r in results.items():
        lines += [f"## {title(name)}", "", conditions_line(r["conditions"]), ""]
        if renderer(name):
            lines += renderer(name)(r["data"])
        else:
            lines += ["```json", json.dumps(r["data"], indent=1), "```", ""]
    return "\n".join(lines).rstrip() + "\n"


def _anchor(title: str) -> str:
    keep = "".join(ch for ch in title.lower() if ch.isalnum() or ch in " -")
    return keep.replace(" ", "-")


# -- the plots --------------------------------------------------------------------------------------------
def plots(folder: Path) -> list[Path]:
    """The PNGs beside the JSON: bench.png (steps/s per layout against its ceiling), fault-matrix.png (detection
    time per phase and signal)."""
    from arm_analysis.report_writer import figure, save_figure
    results, written = read(folder), []
    if "bench" in results:
        layouts = results["bench"]["data"]["layouts"]
        fig = figure(figsize=(7, 3.5))
        ax = fig.subplots()
        names = list(layouts)
        x = range(len(names))
        ax.bar([i - 0.2 for i in x], [layouts[n].get("ceiling_steps_per_s") or 0 for n in names], 0.4,
               label="the middleware alone")
        ax.bar([i + 0.2 for i in x], [layouts[n]["steps_per_s"] for n in names], 0.4, label="the stack")
        ax.set_xticks(list(x), names)
        ax.set_ylabel("steps/s (lockstep)")
        ax.set_title(f"arm bench, {results['bench']['conditions']['date']}")
        ax.legend()
        written.append(save_figure(fig, folder / "bench.png"))
    if "fault-matrix" in results:
        rows = [r for r in results["fault-matrix"]["data"]["rows"] if r.get("detected_s") is not None]
        order = {name: i for i, name in enumerate(("start-up", "stepping", "shutdown", "SIGKILL", "SIGTERM", "SIGSTOP"))}
        cells = sorted({(r["phase"], r["signal"]) for r in rows}, key=lambda c: (order.get(c[0], 9), order.get(c[1], 9)))
        fig = figure(figsize=(7, 3.5))
        ax = fig.subplots()
        for i, cell in enumerate(cells):
            ys = [max(r["detected_s"], 1e-3) for r in rows if (r["phase"], r["signal"]) == cell]
            ax.plot([i] * len(ys), ys, "o", alpha=0.6)
        ax.set_yscale("log")
        ax.set_xticks(range(len(cells)), [f"{p}\n{s}" for p, s in cells], fontsize=7)
        ax.set_ylabel("detected after [s]")
        ax.set_title(f"fault matrix, {results['fault-matrix']['conditions']['date']}")
        written.append(save_figure(fig, folder / "fault-matrix.png"))
    for name, r in results.items():
        if name.startswith("soak-"):
            written.append(soak_plot(r, folder / f"{name}.png"))
    return written


def soak_plot(record: dict, path: Path) -> Path:
    """Each process's resident memory over the run's wall time, and the bag's size on its own axis."""
    from arm_analysis.report_writer import figure, save_figure
    samples = record["data"]["samples"]
    fig = figure(figsize=(7, 3.5))
    ax = fig.subplots()
    for name in sorted({n for s in samples for n in s["rss_mb"]}):
        points = [(s["wall_s"], s["rss_mb"][name]) for s in samples if s["rss_mb"].get(name) is not None]
        ax.plot(*zip(*points), label=name)
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("resident memory [MB]")
    bag = ax.twinx()
    bag.plot([s["wall_s"] for s in samples], [s["bag_mb"] for s in samples], "k:", label="bag")
    bag.set_ylabel("bag on disk [MB] (dotted)")
    ax.legend(loc="center left", fontsize=7)
    ax.set_title(f"soak, {record['conditions']['date']}")
    return save_figure(fig, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m arm_devtools.results_page", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", type=Path, default=Path("docs/results"), help="the folder of the JSON files")
    ap.add_argument("--out", type=Path, default=Path("docs/results.md"))
    ap.add_argument("--no-plots", action="store_true", help="write the page only")
    ap.add_argument("--check", action="store_true", help="exit 1 when --out is not what the JSON gives")
    a = ap.parse_args(argv)
    text = render(a.results)
    if a.check:
        current = a.out.read_text() if a.out.exists() else ""
        if current != text:
            print(f"{a.out} is stale: run `{COMMAND}`", file=sys.stderr)
            return 1
        return 0
    a.out.write_text(text)
    if not a.no_plots:
        plots(a.results)
    print(f"written {a.out}" + ("" if a.no_plots else f" and the plots in {a.results}"), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
