"""The fault matrix's detection times: each row run over the real processes, as its test runs it.

    python benchmarks/fault_matrix.py                      # the CI rows (flex1)
    python benchmarks/fault_matrix.py --all                # every system × node × phase × signal
    python benchmarks/fault_matrix.py --system flex2 --signal SIGSTOP

Each row is checked as its test checks it (`check_row`: a row that fails says FAILED and why). Per row: the
exit code, the detection time (the fault's injection to the moment the launcher knew how the
run ends, from its `run/supervision.json`), the sim's verdict (when the sim's own time-out or the driver's
watchdog ended the run: when the launcher read the sim's end of run, before the sim's process has closed),
the end (to `arm run`'s exit, its analysis included) and the first line of what `arm run` said: a markdown
table on stdout and, with `--json PATH`, the rows as JSON (what `benchmarks/measure_results.py` puts in
docs/results/fault-matrix.json). What each row must do is docs/fault-matrix.md, written from the test.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "integration"))
from test_fault_matrix import CI_ROWS, all_rows, check_row   # noqa: E402  (the rows as the tests check them)


def first_fault_line(stderr: str) -> str:
    lines = [line for line in stderr.splitlines() if line.startswith("stack:") or "error" in line]
    return (lines[0] if lines else stderr.strip().splitlines()[-1] if stderr.strip() else "")[:110]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--all", action="store_true", help="the full matrix (hours on a 2-core machine)")
    ap.add_argument("--system")
    ap.add_argument("--node")
    ap.add_argument("--phase")
    ap.add_argument("--signal")
    ap.add_argument("--json", type=Path, metavar="PATH", help="also write the rows as JSON")
    args = ap.parse_args(argv)
    rows = [r for r in (all_rows() if args.all or args.system else CI_ROWS)
            if all(want is None or want == got for want, got in zip((args.system, args.node, args.phase,
                                                                     args.signal), r))]
    measured = []
    print("| system | node | phase | signal | exit | detected [s] | sim's verdict [s] | ended [s] | what arm run said |")
    print("|---|---|---|---|---|---|---|---|---|")
    for system_name, node, phase, sig in rows:
        with tempfile.TemporaryDirectory() as tmp:
            try:
                row = check_row(system_name, node, phase, sig, Path(tmp) / "run")
            except BaseException as err:   # a row that failed its test, or could not run: said, the others go on
                if isinstance(err, KeyboardInterrupt):
                    raise
                how = "FAILED" if isinstance(err, AssertionError) else "not run"
                said = " ".join(str(err).split())[:300].replace("|", "/")
                print(f"| {system_name} | {node} | {phase} | {sig} | – | – | – | – | {how}: {said} |", flush=True)
                measured.append({"system": system_name, "node": node, "phase": phase, "signal": sig,
                                 "result": how, "said": said})
                continue
        said = first_fault_line(row["stderr"]).replace("|", "/")
        verdict = "–" if row["verdict_s"] is None else f"{row['verdict_s']:.2f}"
        print(f"| {system_name} | {node} | {phase} | {sig} | {row['code']} | {row['detected_s']:.2f} | {verdict} | "
              f"{row['ended_s']:.1f} | {said} |", flush=True)
        measured.append({"system": system_name, "node": node, "phase": phase, "signal": sig, "result": "passed",
                         "code": row["code"], "detected_s": round(row["detected_s"], 3),
                         "verdict_s": None if row["verdict_s"] is None else round(row["verdict_s"], 3),
                         "ended_s": round(row["ended_s"], 2), "said": said})
    if args.json:
        selection = "every row" if args.all else ("the selected rows" if args.system else "the CI rows")
        args.json.write_text(json.dumps({"selection": selection, "rows": measured}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
