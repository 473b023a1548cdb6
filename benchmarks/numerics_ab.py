"""Interleaved A/B of the numpy floor (the twin of a scenario, no middleware) against another checkout. Run:
    git clone /path/to/arm /tmp/base                # the code to compare against, at the commit you want
    eval "$(./arm env)"; python benchmarks/numerics_ab.py --base /tmp/base [--rounds 5] [--duration 20]

Each round runs the twin once with the base checkout's packages and once with this tree's, alternately, each
in a child process of its own (so each imports its own code), and times `simulate` alone, after a run of ten
steps that does the imports. The children also
hash the run's arrays (stamps, states, currents, references), so the table says whether A and B computed the
same doubles. Figures only, never pass/fail: on a shared machine compare the ratio within one invocation.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

CHILD = r"""
import hashlib, json, sys, time
import numpy as np
from arm_common.scenarios import load
from arm_common.system import simulate
scenario, overrides = sys.argv[1], json.loads(sys.argv[2])
system = scenario.split("-")[0]
settings = load(scenario).with_overrides(overrides).settings
simulate(system, {**settings, "duration": 10 * settings["Ts"]})   # imports and gain design apart
t0, c0 = time.perf_counter(), time.process_time()
run = simulate(system, settings)
wall, cpu = time.perf_counter() - t0, time.process_time() - c0
digest = hashlib.sha256()
for a in (run.t, run.x, run.current, run.extra.get("x_ref", np.zeros(0))):
    digest.update(np.ascontiguousarray(a, dtype=float).tobytes())
import arm_sim.stiff_step as where
steps = len(run.t) - 1
print(json.dumps({"steps_per_s": steps / wall, "steps_per_cpu_s": steps / cpu, "sha256": digest.hexdigest(), "code": where.__file__}))
"""


def child_env(base: Path | None) -> dict:
    """This tree's environment, or the same with the base checkout's packages ahead on sys.path."""
    env = dict(os.environ)
    if base is not None:
        packages = sorted(str(p) for p in (base / "src").iterdir() if (p / p.name).is_dir())
        env["PYTHONPATH"] = os.pathsep.join(packages + [env.get("PYTHONPATH", "")])
    return env


def one_run(base: Path | None, scenario: str, overrides: dict) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, scenario, json.dumps(overrides)], env=child_env(base),
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", type=Path, required=True, help="a checkout of the code to compare against")
    ap.add_argument("--scenario", default="flex2-point")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per run")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a scenario setting (float)")
    a = ap.parse_args(argv)
    if not (a.base / "src").is_dir():
        print(f"numerics_ab: --base {a.base} holds no src/ folder: give a checkout of this repository",
              file=sys.stderr)
        return 2
    overrides = {"duration": a.duration}
    for item in a.set:
        key, _, value = item.partition("=")
        try:
            overrides[key] = float(value) if key != "substeps" else int(value)
        except ValueError:
            overrides[key] = value
    base, this = [], []
    for _ in range(a.rounds):
        base.append(one_run(a.base, a.scenario, overrides))
        this.append(one_run(None, a.scenario, overrides))
    same = len({r["sha256"] for r in base + this}) == 1
    print(f"{a.scenario} {overrides}, {a.rounds} interleaved rounds")
    print(f"  base: {base[0]['code']}\n  this: {this[0]['code']}")
    for figure in ("steps_per_s", "steps_per_cpu_s"):   # per CPU second: what a busy machine disturbs least
        b = statistics.median(r[figure] for r in base)
        t = statistics.median(r[figure] for r in this)
        print(f"  {figure:16s} base {b:8.0f} {[round(r[figure]) for r in base]}")
        print(f"  {'':16s} this {t:8.0f} {[round(r[figure]) for r in this]}")
        print(f"  {'':16s} ratio this/base {t / b:.2f} (per round: "
              f"{[round(y[figure] / x[figure], 2) for x, y in zip(base, this)]})")
    print(f"  identical results (sha256 of t, x, current, x_ref): {same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
