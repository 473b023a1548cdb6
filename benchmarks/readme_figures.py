"""Re-measure the README's speed figures and write them, with the date and the machine, to docs/figures.md.

    eval "$(./arm env)"; python benchmarks/readme_figures.py [--repeat 3] [--suite] [--out docs/figures.md]

What it measures (each a command of the README, run as a user would run it):
  - `arm bench --json`: steps/s distributed, composed and the numpy floor (medians of --repeat runs);
  - `python benchmarks/middleware_floor.py --json`: the middleware's own ceiling for our topology;
  - the real-time run of the README at Ts = 5 ms and 1 ms: the latency classes and sim time over wall time;
  - with --suite, the wall time of `./arm test` (the whole CI suite: minutes, so only on request).
Every figure is written with the date, the commit, the cores, the CPU model and the load average before and
after, because on a shared machine the load changes the figures more than any code change does.
Figures only, never pass/fail.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
REALTIME = ("flex2-point", "--set", "clock=realtime", "--set", "command=zoh", "--set", "gains=dlqr",
            "--set", "variant=physical", "--set", "feedforward=physical", "--set", "duration=2")


def say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def machine() -> dict:
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cores": os.cpu_count(), "cpu": model, "load": [round(v, 2) for v in os.getloadavg()]}


def commit() -> str:
    out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT)
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                           text=True, cwd=ROOT).stdout.strip()
    return (out.stdout.strip() or "unknown") + (" (with uncommitted changes)" if dirty else "")


def arm(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    proc = subprocess.run([sys.executable, "-m", "arm_bringup.cli", *args], capture_output=True, text=True, cwd=ROOT)
    if check and proc.returncode != 0:
        raise SystemExit(f"readme_figures: `arm {' '.join(args)}` ended {proc.returncode}: "
                         f"{proc.stderr.strip().splitlines()[-1:] or ''}")
    return proc


def bench(repeat: int, duration: float) -> dict:
    say(f"arm bench: {repeat} x (distributed, composed, floor) of {duration:g} s simulated...")
    return json.loads(arm("bench", "--json", "--repeat", str(repeat), "--duration", str(duration),
                          "--ceiling-seconds", "5").stdout)


def middleware(seconds: float) -> list:
    say(f"middleware_floor.py: 5 topologies x {seconds:g} s of stepping...")
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "middleware_floor.py"), "--json", "--seconds",
                           str(seconds)], capture_output=True, text=True, cwd=ROOT, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def realtime(Ts: float) -> dict:
    say(f"real-time run at Ts = {Ts * 1e3:g} ms (2 s simulated)...")
    with tempfile.TemporaryDirectory() as tmp:
        proc = arm("run", *REALTIME, "--set", f"Ts={Ts}", "--no-plots", "--out", str(Path(tmp) / "rt"), check=False)
        report = Path(tmp) / "rt" / "report.json"
        # A loaded machine can make the run fail (a node stops answering in time): that is a figure too.
        stack = next((line for line in proc.stderr.splitlines() if line.startswith("stack:")), "")
        timing = json.loads(report.read_text()).get("realtime") if report.exists() else None
        return {**(timing or {}), "exit_code": proc.returncode, "stack": stack}


def suite_time() -> dict:
    say("./arm test: the whole CI suite (minutes)...")
    t0 = time.monotonic()
    proc = subprocess.run([str(ROOT / "arm"), "test", "-q"], capture_output=True, text=True, cwd=ROOT)
    last = (proc.stdout.strip().splitlines() or [""])[-1]
    return {"wall_s": round(time.monotonic() - t0, 1), "exit_code": proc.returncode, "pytest": last}


def _layouts(b: dict) -> dict:
    """layout -> {steps_per_s, runs[, ceiling_steps_per_s]}: `arm bench`'s per-layout figures, or the flat
    distributed / composed figures of a bench that has no per-layout ones."""
    if "layouts" in b:
        return b["layouts"]
    return {layout: {"steps_per_s": b[f"{layout}_steps_per_s"], "runs": b[f"{layout}_runs"]}
            for layout in ("distributed", "composed")}


def _n(v: float) -> str:
    return f"{v:,.0f}".replace(",", " ")


def markdown(r: dict) -> str:
    m0, m1 = r["machine_before"], r["machine_after"]
    b = r["bench"]
    lines = [
        "# Measured figures",
        "",
        "Written by `python benchmarks/readme_figures.py` (after `eval \"$(./arm env)\"`); never edited by hand.",
        "Run it again to measure your machine. The figures are medians; compare them as ratios within one run:",
        "on a shared machine the load moves them more than code changes do.",
        "",
        f"- date: {r['date']}; commit {r['commit']}",
        f"- machine: {m0['cores']} cores, {m0['cpu']}",
        f"- load average (1, 5, 15 min): {m0['load']} before, {m1['load']} after "
        f"({'loaded: more runnable processes than cores' if m0['load'][0] > m0['cores'] else 'quiet'})",
        "",
    ]
    if m0["load"][0] > m0["cores"]:
        lines += [f"**Taken on a loaded machine** (a load of {m0['load'][0]:g} on {m0['cores']} cores): these "
                  "figures show the load more than the code; compare only ratios within this run.", ""]
    lines += [
        f"## `arm bench` (flex2-point {b['controller']}, {b['duration_s']:g} s simulated, Ts = 1 ms, policy; "
        f"{b['repeat']} runs each)",
        "",
        "| loop | steps/s (median) | runs | the middleware alone, same processes | ratio |",
        "|---|---|---|---|---|",
    ]
    for layout, f in _layouts(b).items():
        ceiling = f.get("ceiling_steps_per_s")
        ratio = f"{f['steps_per_s'] / ceiling:.2f}" if ceiling else "–"
        lines.append(f"| {layout} | {_n(f['steps_per_s'])} | {', '.join(_n(v) for v in f['runs'])} | "
                     f"{_n(ceiling) if ceiling else '–'} | {ratio} |")
    lines += [
        f"| numpy floor (no middleware) | {_n(b['floor_steps_per_s'])} | "
        f"{', '.join(_n(v) for v in b['floor_runs'])} | | |",
        "",
        f"Composed / distributed {b['composed_over_distributed']:.2f}; "
        f"floor / composed {b['floor_over_composed']:.2f}; "
        f"reports identical in every layout: {b['identical_reports']}. Analysis of the distributed "
        f"recording: {b['analysis']['wall_s']} s, {b['analysis']['peak_rss_mb']} MB.",
        "",
        "## The middleware's ceiling (`python benchmarks/middleware_floor.py`, no computation)",
        "",
        "| topology | steps/s |",
        "|---|---|",
    ]
    lines += [f"| {v['variant']} | {_n(v['steps_per_s'])} |" for v in r["middleware"]]
    lines += ["", "## Real time (`clock=realtime`, dlqr pd_ff, zoh, physical model, 2 s, distributed)", "",
              "| Ts | on time / late / too late / lost | latency median, p99 | period mean, std | sim time / wall |",
              "|---|---|---|---|---|"]
    for Ts, t in r["realtime"].items():
        if "fractions" not in t:
            lines.append(f"| {Ts} | the run ended {t['exit_code']} without a timing record ({t['stack']}) | | | |")
            continue
        f = t["fractions"]
        lines.append(f"| {Ts} | {' / '.join(f'{100 * f[c]:.1f}' for c in ('on_time', 'late', 'too_late', 'lost'))} % | "
                     f"{1e3 * t['latency_s']['median']:.2f} ms, {1e3 * t['latency_s']['p99']:.2f} ms | "
                     f"{1e3 * t['period_s']['mean']:.3f} ms, {1e3 * t['period_s']['std']:.2f} ms | "
                     f"{t['realtime_factor']:.2f} |")
        if t.get("exit_code"):
            lines.append(f"| | (that run ended {t['exit_code']}: {t['stack']}) | | | |")
    lines += ["", "## `./arm test`", ""]
    if r.get("suite"):
        s = r["suite"]
        lines.append(f"{s['wall_s'] / 60:.1f} min wall (exit {s['exit_code']}; pytest: {s['pytest']}).")
    else:
        lines.append("Not measured in this run (it takes minutes: `--suite` measures it).")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3, help="runs of each bench loop (median)")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds of each bench run [s]")
    ap.add_argument("--floor-seconds", type=float, default=10.0, help="wall seconds per middleware topology [s]")
    ap.add_argument("--suite", action="store_true", help="also time `./arm test` (the whole suite)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures.md")
    ap.add_argument("--render", action="store_true", help="only write --out again from its .json (no measuring)")
    a = ap.parse_args(argv)
    if a.render:
        a.out.write_text(markdown(json.loads(a.out.with_suffix(".json").read_text())))
        return 0
    try:
        from arm_analysis.report_writer import null_non_finite
    except ImportError:
        raise SystemExit('readme_figures: the project is not importable: run `eval "$(./arm env)"` first')
    result = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "commit": commit(),
              "machine_before": machine()}
    result["bench"] = bench(a.repeat, a.duration)
    result["middleware"] = middleware(a.floor_seconds)
    result["realtime"] = {f"{Ts * 1e3:g} ms": realtime(Ts) for Ts in (0.005, 0.001)}
    if a.suite:
        result["suite"] = suite_time()
    result["machine_after"] = machine()
    a.out.write_text(markdown(result))
    a.out.with_suffix(".json").write_text(json.dumps(null_non_finite(result), indent=2, allow_nan=False, default=str))
    say(f"written to {a.out} and {a.out.with_suffix('.json')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
