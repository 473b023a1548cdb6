"""`arm test --mutation [MODULE|PACKAGE ...]`: mutation testing of every ROS-free module with mutmut, each against
its own tests (the test files that mirror it: arm_devtools.module_map).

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
import time
from pathlib import Path

from arm_devtools import module_map

# The checkout it mutates: `./arm test --mutation` runs from the repository's root.
ROOT = Path.cwd()


def modules(root: Path) -> dict[str, tuple[str, list[str]]]:
    """Every ROS-free module with its mirrored tests: dotted name -> (its source file, the tests that are its
    specification), paths relative to `root` (arm_devtools.module_map)."""
    ros = module_map.needs_ros(root)
    table = {}
    for name, path in module_map.project_modules(root).items():
        tests = module_map.mirrored_tests(root, name)
        if name not in ros and path.name != "__init__.py" and tests:
            table[name] = (str(path.relative_to(root)), [str(t.relative_to(root)) for t in tests])
    return table


def selected(table: dict, asked: list[str]) -> list[str]:
    """The modules asked for by name or by package (`arm_flex2` is all of its modules); ValueError names the first
    that matches none."""
    chosen = []
    for ask in asked or list(table):
        matches = [name for name in table if name == ask or name.startswith(ask + ".")]
        if not matches:
            raise ValueError(ask)
        chosen += [m for m in matches if m not in chosen]
    return chosen


IGNORED = shutil.ignore_patterns("__pycache__", "*.egg-info", ".hypothesis", "build", "install", "log")


def scratch_copy(dest: Path) -> list[str]:
    """src/, tests/, docs/, pytest.ini and conftest.py copied into `dest`; returns the package folders to put first on
    PYTHONPATH."""
    shutil.copytree(ROOT / "src", dest / "src", ignore=IGNORED, symlinks=True)
    shutil.copytree(ROOT / "tests", dest / "tests", ignore=IGNORED)
    if (ROOT / "docs").is_dir():   # tests that hold the code to the user's reference read it
        shutil.copytree(ROOT / "docs", dest / "docs", ignore=IGNORED)
    shutil.copy(ROOT / "pytest.ini", dest / "pytest.ini")
    shutil.copy(ROOT / "conftest.py", dest / "conftest.py")
    return [str(p) for p in sorted((dest / "src").iterdir()) if (p / "setup.py").is_file()]


def counts(cache: Path) -> dict:
    """Mutants per status from mutmut's cache (ok_killed, bad_survived, bad_timeout, ok_suspicious, untested)."""
    with sqlite3.connect(cache) as db:
        try:
            rows = db.execute("SELECT status, COUNT(*) FROM Mutant GROUP BY status").fetchall()
        except sqlite3.OperationalError:   # mutmut stopped before it made any mutant
            return {}
    return dict(rows)


def survivors(work: Path, env: dict) -> str:
    """The diff of every surviving mutant (`mutmut show` per id)."""
    with sqlite3.connect(work / ".mutmut-cache") as db:
        ids = [r[0] for r in db.execute("SELECT id FROM Mutant WHERE status = 'bad_survived' ORDER BY id")]
    shown = [subprocess.run([sys.executable, "-m", "mutmut", "show", str(i)], cwd=work, env=env,
                            capture_output=True, text=True).stdout for i in ids]
    return "\n".join(shown)


def score(name: str, source: str, status: dict) -> dict:
    """A module's report from its mutants per status: killed (a test failed, it timed out, or mutmut found the
    kill "suspicious": slower than the baseline, which load does) of those run."""
    killed = status.get("ok_killed", 0) + status.get("bad_timeout", 0) + status.get("ok_suspicious", 0)
    total = sum(n for s, n in status.items() if s != "untested")
    return {"module": name, "source": source, "killed": killed, "total": total,
            "survived": status.get("bad_survived", 0), "suspicious": status.get("ok_suspicious", 0),
            "untested": status.get("untested", 0), "score": killed / total if total else float("nan")}


FORK_RUNNER = Path(__file__).with_name("fork_runner.py")   # run by path: never the copy being mutated
# A mutant's run may take this much longer than the unmutated one before mutmut calls its kill "suspicious".
TEST_TIME_BASE_S = 5.0


def run_mutmut(work: Path, source: str, tests: list[str], env: dict, time_limit: float | None) -> int | None:
    """mutmut over `source` in the scratch copy `work`, each mutant against `tests` in a fork of a warm server
    (arm_devtools.fork_runner), stopped after `time_limit`; mutmut's exit code (`mutmut_run`)."""
    socket_path = work / ".fork-runner.sock"
    server = subprocess.Popen([sys.executable, str(FORK_RUNNER), "serve", str(socket_path)], cwd=work, env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        wait_for_socket(socket_path, server)
        # mutmut counts only exit code 1 as a kill; the runner gives 1 for any failed run (a mutant that breaks
        # the module's import is a collection error, and killed as surely).
        runner = f"{sys.executable} -S {FORK_RUNNER} run {socket_path} -x -q {' '.join(tests)}"
        code = mutmut_run(work, source, runner, env, time_limit)
        recheck_timeouts(work, source, tests, env)
        return code
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait()


def wait_for_socket(path: Path, server: subprocess.Popen, timeout_s: float = 120.0) -> None:
    """Until the server listens (its imports take a few seconds); RuntimeError when it ended first."""
    deadline = time.monotonic() + timeout_s
    while not path.exists():
        if server.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"the fork runner did not start (exit {server.poll()})")
        time.sleep(0.05)


def mutmut_run(work: Path, source: str, runner: str, env: dict, time_limit: float | None,
               mutant: str | None = None) -> int | None:
    """`mutmut run` (of one `mutant` id, or all) with `runner`, stopped after `time_limit`; its exit code (None when
    stopped: mutmut's codes are bit flags, 1 a fatal error such as tests that fail unmutated)."""
    mutmut = subprocess.Popen([sys.executable, "-m", "mutmut", "run", *([mutant] if mutant else []),
                               "--paths-to-mutate", source, "--runner", runner, "--tests-dir", "tests",
                               "--test-time-base", str(TEST_TIME_BASE_S), "--no-progress", "--simple-output"],
                              cwd=work, env=env, stdout=subprocess.DEVNULL, start_new_session=True)
    try:
        return mutmut.wait(timeout=time_limit)
    except subprocess.TimeoutExpired:
        os.killpg(mutmut.pid, signal.SIGTERM)   # mutmut and the test run it started
        mutmut.wait()
        return None


def recheck_timeouts(work: Path, source: str, tests: list[str], env: dict) -> None:
    """Each mutant that timed out, run again by a fresh interpreter: mutmut's timeout is ten times the unmutated
    run, short for a fork, so on a loaded machine a surviving mutant could pass for a timed-out (killed) one."""
    with sqlite3.connect(work / ".mutmut-cache") as db:
        ids = [r[0] for r in db.execute("SELECT id FROM Mutant WHERE status = 'bad_timeout' ORDER BY id")]
    # (mutmut splits the runner, no shell: hence sh -c.)
    runner = f"sh -c '{sys.executable} -m pytest -x -q {' '.join(tests)} || exit 1'"
    for mutant in ids:
        mutmut_run(work, source, runner, env, None, str(mutant))


def run_module(name: str, source: str, tests: list[str], keep: Path | None, time_limit: float | None = None) -> dict:
    """One module's mutation run in a scratch copy of the checkout; its report (`score`), and with `keep` its
    survivors' diffs in `<keep>/<module>.survivors.diff`."""
    work = Path(tempfile.mkdtemp(prefix=f"arm-mutation-{name}-"))
    try:
        packages = scratch_copy(work)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(packages + [os.environ.get("PYTHONPATH", "")]))
        code = run_mutmut(work, source, tests, env, time_limit)
        status = counts(work / ".mutmut-cache")
        if not status and code is not None and code & 1:
            return {"module": name, "source": source, "score": float("nan"),
                    "error": "not measured: its tests fail without a mutant (mutmut's baseline run)"}
        report = score(name, source, status)
        if keep is not None:
            keep.mkdir(parents=True, exist_ok=True)
            (keep / f"{name}.survivors.diff").write_text(survivors(work, env))
        return report
    finally:
        shutil.rmtree(work, ignore_errors=True)


def report_line(r: dict) -> str:
    """A module's line: killed of total, the score, and what survived, was suspicious or was not run."""
    if "error" in r:
        return f"{r['module']:44s} {r['error']}"
    return (f"{r['module']:44s} {r['killed']:4d} / {r['total']:4d} killed ({100 * r['score']:.1f} %), "
            f"{r['survived']} survived, {r['suspicious']} suspicious, {r['untested']} not run (time limit)")


RECORD = Path("docs/results/mutation.json")
PAGE = Path("docs/results.md")


def recorded(path: Path, report: dict, conditions: dict, modules_with_tests: int) -> dict:
    """The results file's figures with `report` in place of its module's earlier score: each module keeps the date
    and commit it was measured at, since a census of every module spans many runs."""
    import json
    data = json.loads(path.read_text())["data"] if path.is_file() else {"scores": {}}
    entry = {k: report[k] for k in ("killed", "total", "survived", "suspicious", "untested")}
    data["scores"][report["module"]] = {**entry, "date": conditions["date"], "commit": conditions["commit"]}
    data["scores"] = dict(sorted(data["scores"].items()))
    data["modules_with_tests"] = modules_with_tests
    return data


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="arm test --mutation", description=__doc__.splitlines()[0])
    p.add_argument("modules", nargs="*", help="modules or packages (default: every ROS-free module with tests)")
    p.add_argument("--target", type=float, default=0.9, help="fraction of mutants to kill (default 0.9)")
    p.add_argument("--survivors", type=Path, help="write each module's surviving mutants (diffs) here")
    p.add_argument("--time-limit", type=float, help="seconds per module; the mutants not reached are not run")
    p.add_argument("--list", action="store_true", help="list the modules and their tests, run nothing")
    p.add_argument("--record", action="store_true",
                   help=f"keep each module's score in {RECORD} (for the results page), beside those measured before")
    return p


def main(argv=None) -> int:
    """0 when every module reached the target, 1 when one did not, 2 outside the repository or for a name that is
    no ROS-free module with tests."""
    args = parser().parse_args(argv)
    if not (ROOT / "src").is_dir() or not (ROOT / "pytest.ini").is_file():
        print(f"arm test --mutation: {ROOT} is not the repository's root (no src/ and pytest.ini): run it there",
              file=sys.stderr)
        return 2
    table = modules(ROOT)
    try:
        names = selected(table, args.modules)
    except ValueError as err:
        print(f"arm test --mutation: no ROS-free module with tests is {str(err)!r} or in it; e.g. "
              f"{', '.join(list(table)[:3])}", file=sys.stderr)
        return 2
    if args.list:
        for name in names:
            print(f"{name:44s} {' '.join(table[name][1])}")
        return 0
    below = []
    for name in names:
        r = run_module(name, *table[name], args.survivors, args.time_limit)
        print(report_line(r), flush=True)
        if args.record and "error" not in r:
            from arm_devtools import results_page
            conditions = results_page.start("arm test --mutation --record", ROOT)
            data = recorded(ROOT / RECORD, r, conditions, len(table))
            results_page.write_result((ROOT / RECORD).parent, "mutation", conditions, data)
            (ROOT / PAGE).write_text(results_page.render((ROOT / RECORD).parent))   # the page shows it at once
        if not r["score"] >= args.target:
            below.append(name)
    if below:
        print(f"below the target of {100 * args.target:.0f} %: {', '.join(below)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
