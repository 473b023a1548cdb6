"""Measure the project's figures and write them, with their conditions, to docs/results/*.json; then write the
results page (docs/results.md) from them.

    eval "$(./arm env)"; python benchmarks/measure_results.py [--only GROUP,...] [--quick] [--out docs/results]

The groups (each one JSON file, each a command of the docs, run as a user would run it):
  reproduction  the published numbers through the stack: flex2's Table 3 (pd, pd_ff, pid_ff, 20 s each), rrr's
                Table 4 rows 1a, 2a and 5a, rpp's step for its three controllers, flex1's step;
  bench         `arm bench --json`: steps/s per layout against the middleware's ceiling, the numpy floor, 1 kHz
                real time per layout, the machine's real-time floor;
  middleware    `python -m arm_devtools.middleware_floor --json`: the topologies with no computation;
  realtime      the real-time run of docs/running.md at Ts = 5 ms and 1 ms (2 s each);
  fault-matrix  `python benchmarks/fault_matrix.py --json` (the CI rows; `--all-faults` for the whole matrix);
  suite         the wall time of `./arm test` (the whole CI suite: only when asked by name).
`--quick` shortens the bench (5 s runs, 3 s ceilings, 5 s of real time) for a first look; the conditions each
file records say which options ran. Figures only, never pass/fail.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GROUPS = ("reproduction", "bench", "middleware", "realtime", "fault-matrix", "suite")
DEFAULT = ("reproduction", "bench", "middleware", "realtime", "fault-matrix")
REALTIME = ("flex2-point", "--set", "clock=realtime", "--set", "command=zoh", "--set", "gains=dlqr",
            "--set", "variant=physical", "--set", "feedforward=physical", "--set", "duration=2")


def say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def arm(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    proc = subprocess.run([sys.executable, "-m", "arm_bringup.cli", *args], capture_output=True, text=True, cwd=ROOT)
    if check and proc.returncode not in (0, 3):
        raise SystemExit(f"measure_results: `arm {' '.join(args)}` ended {proc.returncode}: "
                         f"{proc.stderr.strip().splitlines()[-1:] or ''}")
    return proc


def report_of(scenario: str, *settings: str) -> dict:
    """`arm run SCENARIO --set ... --no-plots` into a scratch folder; its report.json."""
    with tempfile.TemporaryDirectory() as tmp:
        args = [a for s in settings for a in ("--set", s)]
        say(f"arm run {scenario} {' '.join(settings)}...")
        arm("run", scenario, *args, "--no-plots", "--out", str(Path(tmp) / "run"))
        return json.loads((Path(tmp) / "run" / "report.json").read_text())


def reproduction(_args) -> dict:
    flex2 = []
    for controller, layout in (("pd", "distributed"), ("pd_ff", "composed"), ("pid_ff", "composed")):
        r = report_of("flex2-point", f"controller={controller}", f"layout={layout}")
        published = r.get("published") or {}
        flex2.append({"controller": controller, "layout": layout,
                      "errors": {e: {"ours": r["errors"][e]["signed"], "published": published.get(e, {}).get("published")}
                                 for e in ("e1", "e3", "e5", "e7")}})
    rrr = []
    for case in ("1a", "2a", "5a"):
        r = report_of("rrr-square", f"case={case}", "mass_matrix=published", "layout=composed")
        rrr.append({"case": case, "ours": [r["E"], *r["tau_max"]],
                    "published": [r["published"]["E"], *r["published"]["tau_max"]]})
    rpp = []
    for controller in ("pid_parallel", "pid_interactive", "lqr"):
        r = report_of("rpp-step", f"controller={controller}", "layout=composed")
        rpp.append({"controller": controller,
                    "overshoot_pct": [r["step"][j]["overshoot_pct"] for j in sorted(r["step"])],
                    "peak_effort": [r["step"][j]["peak_effort"] for j in sorted(r["step"])]})
    f1 = report_of("flex1-step")
    return {"flex2": flex2, "rrr": rrr, "rpp": rpp, "flex1": f1["step"]}


def bench(args) -> dict:
    options = (dict(duration=5, repeat=1, ceiling_seconds=3, realtime_seconds=5) if args.quick else
               dict(duration=20, repeat=3, ceiling_seconds=5, realtime_seconds=20))
    say(f"arm bench {options} (minutes)...")
    proc = arm("bench", "--json", "--repeat", str(options["repeat"]), "--duration", str(options["duration"]),
               "--ceiling-seconds", str(options["ceiling_seconds"]), "--realtime-seconds",
               str(options["realtime_seconds"]))
    return {**json.loads(proc.stdout), "options": options}


def middleware(args) -> dict:
    seconds = 3 if args.quick else 10
    say(f"middleware_floor: every topology x {seconds} s...")
    proc = subprocess.run([sys.executable, "-m", "arm_devtools.middleware_floor", "--json", "--seconds", str(seconds)],
                          capture_output=True, text=True, cwd=ROOT, check=True)
    return {"seconds": seconds, "variants": json.loads(proc.stdout.strip().splitlines()[-1])}


def realtime(_args) -> dict:
    runs = []
    for Ts in (0.005, 0.001):
        say(f"real-time run at Ts = {Ts * 1e3:g} ms (2 s simulated)...")
        with tempfile.TemporaryDirectory() as tmp:
            proc = arm("run", *REALTIME, "--set", f"Ts={Ts}", "--no-plots", "--out", str(Path(tmp) / "rt"), check=False)
            report = Path(tmp) / "rt" / "report.json"
            stack = next((line for line in proc.stderr.splitlines() if line.startswith("stack:")), "")
            timing = json.loads(report.read_text()).get("realtime") if report.exists() else None
            runs.append({**(timing or {}), "Ts_ms": Ts * 1e3, "duration_s": 2.0, "exit_code": proc.returncode,
                         "stack": stack})
    return {"runs": runs}


def fault_matrix(args) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "rows.json"
        cmd = [sys.executable, str(ROOT / "benchmarks" / "fault_matrix.py"), "--json", str(out)]
        cmd += ["--all"] if args.all_faults else []
        say("the fault matrix's rows (minutes)...")
        subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
        return json.loads(out.read_text())


def suite(_args) -> dict:
    say("./arm test: the whole CI suite (many minutes)...")
    t0 = time.monotonic()
    proc = subprocess.run([str(ROOT / "arm"), "test", "-q"], capture_output=True, text=True, cwd=ROOT)
    last = (proc.stdout.strip().splitlines() or [""])[-1]
    return {"wall_s": round(time.monotonic() - t0, 1), "exit_code": proc.returncode, "pytest": last}


MEASURE = {"reproduction": reproduction, "bench": bench, "middleware": middleware, "realtime": realtime,
           "fault-matrix": fault_matrix, "suite": suite}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", help=f"comma-separated groups (default: {','.join(DEFAULT)}; also: suite)")
    ap.add_argument("--quick", action="store_true", help="a short bench and middleware floor")
    ap.add_argument("--all-faults", action="store_true", help="the whole fault matrix (hours), not the CI rows")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "results")
    a = ap.parse_args(argv)
    groups = a.only.split(",") if a.only else list(DEFAULT)
    unknown = [g for g in groups if g not in GROUPS]
    if unknown:
        raise SystemExit(f"measure_results: unknown group {unknown[0]!r}: allowed {', '.join(GROUPS)}")
    try:
        from arm_devtools import results_page
    except ImportError:
        raise SystemExit('measure_results: the project is not importable: run `eval "$(./arm env)"` first')
    for group in groups:
        command = "python benchmarks/measure_results.py --only " + group \
            + (" --quick" if a.quick and group in ("bench", "middleware") else "") \
            + (" --all-faults" if a.all_faults and group == "fault-matrix" else "")
        conditions = results_page.start(command, ROOT)
        path = results_page.write_result(a.out, group, conditions, MEASURE[group](a))
        say(f"written {path}")
    results_page.main(["--results", str(a.out), "--out", str(a.out.parent / "results.md")])
    return 0


if __name__ == "__main__":
    sys.exit(main())
