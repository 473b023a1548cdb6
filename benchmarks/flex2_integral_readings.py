"""Every reading of flex2's integral action tried against the published tables: prints the table.

    eval "$(./arm env)"; python benchmarks/flex2_integral_readings.py [--jobs N] [--cases point,1/0.05,...]
                                                  [--readings as_run,exact,...] [--results FILE.jsonl]

Control-law readings run pid_ff through the twin's loop (`arm_flex2.studies.integral_readings`); the statistic
readings re-read the as-run pd, pd_ff and pid_ff runs. Point case: Table 3's pid_ff e1, e3, e5, e7 beside the
published column. Rotating cases (published values held out): pid_ff e5 and its shift from the as-run reading;
the held-out tables put the published e5 0.0010–0.0013 rad above ours (toward zero) in every case.
A study command, not a test: 0.5–1 min per 20 s run and core. `--results` keeps every finished run (one JSON line
each) and a second call with the same file runs only what is missing, then prints the tables.
"""
from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor

from arm_flex2.studies import integral_readings as ir
from arm_flex2.published_tables import TABLE3
from arm_common.scenarios import load

ROTATING = ((1.0, 0.05), (1.0, 0.10), (0.1, 0.10), (0.1, 0.05))
POSITION = ("e1", "e3", "e5", "e7")
ERROR_BOUND = 1.0     # rad after 5 s: an unstable reading (its angles wind round instead of passing 1e4)


def case_settings(case: str, controller: str) -> dict:
    if case == "point":
        return load("flex2-point").with_overrides({"controller": controller}).settings
    m2, L2 = (float(v) for v in case.split("/"))
    return load("flex2-rotating").with_overrides({"controller": controller, "m2": m2, "L2": L2}).settings


def one_run(job):
    reading_name, case, controller = job
    reading = ir.BY_NAME[reading_name]
    run = ir.run_reading(reading, case_settings(case, controller), error_bound=ERROR_BOUND)
    if run.diverged_at is not None:
        return job, {"diverged_at": run.diverged_at}
    tables = {s: run.table(s) for s in ir.STATISTICS}
    return job, {"diverged_at": None, "tables": tables}


def read_results(path) -> dict:
    if not path:
        return {}
    try:
        with open(path) as f:
            lines = [json.loads(line) for line in f if line.strip()]
    except FileNotFoundError:
        return {}
    return {tuple(r.pop("job")): r for r in lines}


def _cell(res, error, base=None) -> str:
    if res is None:
        return "-"
    if res["diverged_at"] is not None:
        return f"unstable {res['diverged_at']:.3g} s"
    value = res["tables"]["max_abs"][error]
    if base is None or base["diverged_at"] is not None:
        return f"{value:.6f}"
    return f"{value:.6f} ({value - base['tables']['max_abs'][error]:+.6f})"


def _rows(head, rows) -> str:
    width = max(14, *(len(c) for r in rows for c in r[1:])) if rows else 14
    lines = [f"{head[0]:<16}" + "".join(f"  {h:>{width}}" for h in head[1:])]
    lines += [f"{r[0]:<16}" + "".join(f"  {c:>{width}}" for c in r[1:]) for r in rows]
    return "\n".join(lines)


def point_table(results, readings) -> str:
    """Table 3's pid_ff column under each control-law reading."""
    rows = [["published"] + [f"{TABLE3['pid_ff'][e]:.6f}" for e in POSITION]]
    rows += [[r.name] + [_cell(results.get((r.name, "point", "pid_ff")), e) for e in POSITION]
             for r in readings if r.kind == "law"]
    return _rows(["reading"] + [f"T3 {e}" for e in POSITION], rows)


def rotating_table(results, readings, cases, error) -> str:
    """One error of pid_ff in each rotating case under each reading, with its shift from the as-run reading."""
    rot = [c for c in cases if c != "point"]
    rows = [[r.name] + [_cell(results.get((r.name, c, "pid_ff")), error,
                              None if r is ir.AS_RUN else results.get(("as_run", c, "pid_ff"))) for c in rot]
            for r in readings if r.kind == "law"]
    return _rows(["reading"] + [f"{error} {c}" for c in rot], rows)


def statistic_table(results, cases) -> str:
    lines = [f"{'statistic':<16}{'case':>10}{'ctrl':>8}" + "".join(f"{e:>12}" for e in ("e1", "e3", "e5", "e7"))]
    for s in ir.STATISTICS:
        for c in cases:
            for ctrl in ("pd", "pd_ff", "pid_ff"):
                res = results.get(("as_run", c, ctrl))
                if res is None or res["diverged_at"] is not None:
                    continue
                t = res["tables"][s]
                lines.append(f"{s:<16}{c:>10}{ctrl:>8}" + "".join(f"{t[e]:>12.6f}" for e in POSITION))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="point," + ",".join(f"{m}/{L}" for m, L in ROTATING),
                    help="point and/or M2/L2 (comma-separated)")
    ap.add_argument("--readings", default=",".join(r.name for r in ir.READINGS if r.kind == "law"))
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--results", help="JSON-lines file of finished runs: read, then appended to")
    a = ap.parse_args(argv)
    cases = a.cases.split(",")
    names = a.readings.split(",")
    unknown = [n for n in names if n not in ir.BY_NAME]
    if unknown:
        print(f"unknown reading(s) {unknown}; known: {', '.join(ir.BY_NAME)}", file=sys.stderr)
        return 2
    readings = [ir.BY_NAME[n] for n in names]
    jobs = [(r.name, c, "pid_ff") for r in readings if r.kind == "law" for c in cases]
    jobs += [("as_run", c, ctrl) for c in cases for ctrl in ("pd", "pd_ff", "pid_ff")]
    results = read_results(a.results)
    jobs = [j for j in dict.fromkeys(jobs) if j not in results]
    with ProcessPoolExecutor(max_workers=a.jobs) as pool:
        for job, res in pool.map(one_run, jobs):
            results[job] = res
            print(f"done {job}", file=sys.stderr, flush=True)
            if a.results:
                with open(a.results, "a") as f:
                    f.write(json.dumps({"job": job, **res}) + "\n")
    if "point" in cases:
        print("Control-law readings, Table 3 (point) pid_ff:")
        print(point_table(results, readings))
    if any(c != "point" for c in cases):
        for error in ("e5", "e3"):
            print(f"\nControl-law readings, rotating cases (m2/L2) pid_ff {error} (shift from as_run):")
            print(rotating_table(results, readings, cases, error))
    print("\nStatistic readings (as-run runs; each statistic over [15, 20] s):")
    print(statistic_table(results, cases))
    return 0


if __name__ == "__main__":
    sys.exit(main())
