"""`arm test --mutation [MODULE ...]`: mutation testing of the core modules with mutmut, each against its own tests.

mutmut rewrites the file it mutates, so each module is mutated in a scratch copy of `src/` and `tests/` (never in
the working tree), with the copy's packages first on PYTHONPATH. A mutant is killed when one of the module's
tests fails on it (or it times out); the score is killed / mutants run. With `--time-limit S` a module's run stops
after S seconds and the mutants not reached are reported as not run. docs/testing.md lists the scores and, for every
survivor, why it is equivalent. Like the rest of `arm test`, the exit code is a test runner's: 0 when every module
reached `--target`, 1 when one did not, 2 for an unknown module.
"""
from __future__ import annotations

import argparse
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]

# module name -> (its source file, the tests that are its specification)
MODULES = {
    "flex2_model": ("src/arm_models/arm_models/flex2/model.py", ["tests/core/test_flex2_model.py"]),
    "rrr_model": ("src/arm_models/arm_models/rrr/model.py", ["tests/core/test_rrr_model.py"]),
    "lqr_pid": ("src/arm_control/arm_control/flex2/lqr_pid.py", ["tests/core/test_flex2_laws.py"]),
    "driver": ("src/arm_motor_drive/arm_motor_drive/driver.py",
               ["tests/core/test_driver.py", "tests/core/test_driver_step.py"]),
    "lockstep": ("src/arm_common/arm_common/lockstep.py", ["tests/core/test_lockstep.py"]),
    "cdr": ("src/arm_common/arm_common/cdr.py", ["tests/core/test_cdr.py"]),
    "step_metrics": ("src/arm_analysis/arm_analysis/step_metrics.py", ["tests/core/test_step_metrics.py"]),
}
IGNORED = shutil.ignore_patterns("__pycache__", "*.egg-info", ".hypothesis", "build", "install", "log")


def scratch_copy(dest: Path) -> list[str]:
    """src/, tests/ and pytest.ini copied into `dest`; returns the package folders to put first on PYTHONPATH."""
    shutil.copytree(ROOT / "src", dest / "src", ignore=IGNORED, symlinks=True)
    shutil.copytree(ROOT / "tests", dest / "tests", ignore=IGNORED)
    shutil.copy(ROOT / "pytest.ini", dest / "pytest.ini")
    return [str(p) for p in sorted((dest / "src").iterdir()) if (p / "setup.py").is_file()]


def counts(cache: Path) -> dict:
    """Mutants per status from mutmut's cache (ok_killed, bad_survived, bad_timeout, ok_suspicious, untested)."""
    with sqlite3.connect(cache) as db:
        rows = db.execute("SELECT status, COUNT(*) FROM Mutant GROUP BY status").fetchall()
    return dict(rows)


def survivors(work: Path, env: dict) -> str:
    """The diff of every surviving mutant (`mutmut show` per id)."""
    with sqlite3.connect(work / ".mutmut-cache") as db:
        ids = [r[0] for r in db.execute("SELECT id FROM Mutant WHERE status = 'bad_survived' ORDER BY id")]
    shown = [subprocess.run([sys.executable, "-m", "mutmut", "show", str(i)], cwd=work, env=env,
                            capture_output=True, text=True).stdout for i in ids]
    return "\n".join(shown)


def run_module(name: str, keep: Path | None, time_limit: float | None = None) -> dict:
    source, tests = MODULES[name]
    work = Path(tempfile.mkdtemp(prefix=f"arm-mutation-{name}-"))
    try:
        packages = scratch_copy(work)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(packages + [os.environ.get("PYTHONPATH", "")]))
        # mutmut counts only exit code 1 as a kill: a mutant that breaks the module's import makes pytest exit
        # 2 (a collection error), and is killed as surely. (mutmut splits the runner, no shell: hence sh -c.)
        runner = f"sh -c '{sys.executable} -m pytest -x -q {' '.join(tests)} || exit 1'"
        mutmut = subprocess.Popen([sys.executable, "-m", "mutmut", "run", "--paths-to-mutate", source,
                                   "--runner", runner, "--tests-dir", "tests", "--no-progress", "--simple-output"],
                                  cwd=work, env=env, stdout=subprocess.DEVNULL, start_new_session=True)
        try:
            mutmut.wait(timeout=time_limit)
        except subprocess.TimeoutExpired:
            os.killpg(mutmut.pid, signal.SIGTERM)   # mutmut and the test run it started
            mutmut.wait()
        status = counts(work / ".mutmut-cache")
        # "Suspicious" is mutmut's word for a kill whose tests ran slower than the baseline (load does that).
        killed = status.get("ok_killed", 0) + status.get("bad_timeout", 0) + status.get("ok_suspicious", 0)
        total = sum(n for s, n in status.items() if s != "untested")
        report = {"module": name, "source": source, "killed": killed, "total": total,
                  "survived": status.get("bad_survived", 0), "suspicious": status.get("ok_suspicious", 0),
                  "untested": status.get("untested", 0), "score": killed / total if total else float("nan")}
        if keep is not None:
            keep.mkdir(parents=True, exist_ok=True)
            (keep / f"{name}.survivors.diff").write_text(survivors(work, env))
        return report
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="arm test --mutation", description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", help=f"default: all of {', '.join(MODULES)}")
    parser.add_argument("--target", type=float, default=0.9, help="fraction of mutants to kill (default 0.9)")
    parser.add_argument("--survivors", type=Path, help="write each module's surviving mutants (diffs) here")
    parser.add_argument("--time-limit", type=float, help="seconds per module; the mutants not reached are not run")
    args = parser.parse_args(argv)
    unknown = [m for m in args.modules if m not in MODULES]
    if unknown:
        print(f"arm test --mutation: unknown module {unknown[0]!r}; one of {', '.join(MODULES)}", file=sys.stderr)
        return 2
    below = []
    for name in args.modules or MODULES:
        r = run_module(name, args.survivors, args.time_limit)
        print(f"{name:14s} {r['killed']:4d} / {r['total']:4d} killed ({100 * r['score']:.1f} %), "
              f"{r['survived']} survived, {r['suspicious']} suspicious, {r['untested']} not run (time limit)   "
              f"{r['source']}",
              flush=True)
        if not r["score"] >= args.target:
            below.append(name)
    if below:
        print(f"below the target of {100 * args.target:.0f} %: {', '.join(below)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
