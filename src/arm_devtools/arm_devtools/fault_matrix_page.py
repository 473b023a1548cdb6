"""docs/fault-matrix.md: the fault matrix as its tests define it, written from the tests' own rows and expected
outcomes (tests/integration/test_fault_matrix.py: `all_rows`, `CI_ROWS`, `expected`, its time-outs; the
launcher's rows from tests/integration/test_launcher_death.py: `ROWS`, `CI_ROWS`, `expected_exit`, `BOUND_S`).

    python -m arm_devtools.fault_matrix_page [--root .] [--out docs/fault-matrix.md] [--check]

Run from a checkout (the test is read from `--root`), in the project's environment (the rows are every node of
every registered system). `--check` exits 1 when the page is not what the test gives; a test runs it, so a
change to the matrix that leaves the page behind turns red.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib.util
import io
import sys
from pathlib import Path

COMMAND = "python -m arm_devtools.fault_matrix_page"
TEST = Path("tests") / "integration" / "test_fault_matrix.py"
LAUNCHER_TEST = TEST.with_name("test_launcher_death.py")


def load_test(root: Path, test: Path = TEST):
    """The test module, imported from the checkout at `root` (with its helpers on the path), quietly."""
    folder = str((root / test).parent.resolve())
    if folder not in sys.path:
        sys.path.insert(0, folder)
    spec = importlib.util.spec_from_file_location(test.stem, root / test)
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault(spec.name, module)   # dataclasses look their module up there
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        spec.loader.exec_module(module)   # resolving the systems' runs may print (rrr's planner)
    return module


def _codes(outcome) -> str:
    codes = " or ".join(str(c) for c in outcome.exit_codes)
    return codes + (", or 0 (completes)" if outcome.may_complete else "")


def _exit(code: int) -> str:
    return f"killed ({code})" if code < 0 else str(code)


def render_launcher(t) -> list[str]:
    """The launcher's rows: `arm run` itself killed or its terminal closed."""
    lines = [
        "## The launcher", "",
        f"`arm run` itself signalled ({', '.join(t.SIGNALS)}: killed, or its terminal closed) in every layout "
        f"({', '.join(t.LAYOUTS)}; `warm` is `arm run` forked from the run server as a sweep starts it, its "
        f"containers forks of it) × {{{', '.join(t.PHASES)}}}: {len(t.ROWS)} rows, from "
        f"`{LAUNCHER_TEST.as_posix()}`. What happens, and why: "
        "[faults.md](faults.md#when-the-launcher-dies).", "",
        "- **start-up**: the signal is sent once every process of the run exists; **stepping**: once the sim has "
        "announced a step past 0. `arm run` is held (SIGSTOP) while its processes are listed and signalled, so "
        "that the list cannot change; they are found by ancestry and by the launcher their environment names, "
        "never by name.",
        f"- Every row must: leave no process of the run alive {t.BOUND_S:g} s after the signal; exit with its code; "
        "and leave no bag, or one that rosbags reads, whose `/joint_states` are gap-free from step 0 and hold "
        "every step the sim had announced before the signal.",
        f"- CI runs {len(t.CI_ROWS)} rows (marked below); the others run with `./arm test -m slow`.", "",
        "| layout | phase | signal | `arm run`'s exit | bound [s] | CI |", "|---|---|---|---|---|---|"]
    for layout, phase, sig in t.ROWS:
        ci = "yes" if (layout, phase, sig) in t.CI_ROWS else ""
        lines.append(f"| {layout} | {phase} | {sig} | {_exit(t.expected_exit(sig))} | {t.BOUND_S:g} | {ci} |")
    return lines + [""]


def render(t, launcher=None) -> str:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        rows = list(t.all_rows())
    systems = sorted({r[0] for r in rows})
    lines = [
        "# The fault matrix", "",
        f"Every node of every registered system (the recorder included) × {{{', '.join(t.PHASES)}}} × "
        f"{{{', '.join(t.SIGNALS)}}}: {len(rows)} rows, each a run of the real processes with the signal sent to "
        "that node's own process while `arm run` runs. Written by "
        f"`{COMMAND}` from `{TEST.as_posix()}` (its rows and their expected outcomes); never edited by hand. What "
        "happens in each case, and why: [faults.md](faults.md). The measured detection times: "
        "[results.md](results.md#the-fault-matrixs-detection-times).", "",
        "## How a row runs", "",
        f"- The run is the system's conformance scenario with `{' '.join(t.TIMEOUTS)}` (shorter time-outs than the "
        "defaults, so that a hung node is found sooner).",
        "- **start-up**: the signal is sent as soon as the processes exist; **stepping**: once the sim has announced "
        f"a step past 0 (the run is up to {t.STEPPING_STEPS} steps, within the scenario's own length); **shutdown**: "
        "once the sim has printed its end of run, with `arm run` itself held (SIGSTOP) for that moment so that its "
        "own stop signal cannot come first.",
        "- Every row must: print no traceback; exit with its code and name the node in what `arm run` says (or, "
        "where a stop request may let the run complete, say `run complete`); end within its bound, from the signal "
        "to `arm run`'s exit; and leave a bag that rosbags and mcap_ros2 read, whose `/joint_states` are gap-free "
        "from step 0 and hold every step the sim had announced before the fault (or say `no step was recorded`).",
        f"- The bound is {t.BASE_BOUND_S:g} s, plus for SIGSTOP its phase's time-outs: "
        + ", ".join(f"{phase} +{bound:g} s" for phase, bound in t.HANG_BOUND_S.items())
        + ". It is a guarantee, not a speed figure.",
        f"- CI runs {len(t.CI_ROWS)} rows (marked below); the others run with `./arm test -m slow` or "
        "`python benchmarks/fault_matrix.py --all`.", "",
        "## Expected outcome by phase and signal", "",
        "| phase | signal | a node's exit | the recorder's exit | bound [s] |", "|---|---|---|---|---|"]
    any_system, any_node = systems[0], next(r[1] for r in rows if r[1] != "recorder")
    for phase in t.PHASES:
        for sig in t.SIGNALS:
            node, rec = t.expected(any_system, any_node, phase, sig), t.expected(any_system, "recorder", phase, sig)
            lines.append(f"| {phase} | {sig} | {_codes(node)} | {_codes(rec)} | {node.bound_s:g} |")
    lines += ["", "## Every row", ""]
    for name in systems:
        mine = [r for r in rows if r[0] == name]
        lines += [f"### {name}", "", "| node | phase | signal | exit | bound [s] | CI |", "|---|---|---|---|---|---|"]
        for _, node, phase, sig in mine:
            o = t.expected(name, node, phase, sig)
            lines.append(f"| {node} | {phase} | {sig} | {_codes(o)} | {o.bound_s:g} | {'yes' if o.in_ci else ''} |")
        lines.append("")
    if launcher is not None:
        lines += render_launcher(launcher)
    return "\n".join(lines).rstrip() + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog=COMMAND, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", type=Path, default=Path("."), help="the checkout holding the test")
    ap.add_argument("--out", type=Path, default=Path("docs/fault-matrix.md"))
    ap.add_argument("--check", action="store_true", help="exit 1 when --out is not what the test gives")
    a = ap.parse_args(argv)
    if not (a.root / TEST).is_file():
        print(f"{COMMAND}: error: no {TEST} under {a.root}: run it from a checkout, or pass --root", file=sys.stderr)
        return 2
    text = render(load_test(a.root), load_test(a.root, LAUNCHER_TEST))
    if a.check:
        if (a.out.read_text() if a.out.exists() else "") != text:
            print(f"{a.out} is stale: run `{COMMAND}`", file=sys.stderr)
            return 1
        return 0
    a.out.write_text(text)
    print(f"written {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
