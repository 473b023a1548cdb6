"""`arm sweep NAME [--jobs N] [--set key=value ...] [--out DIR] [--results DIR] [--scheduler tcp://HOST:PORT]`:
the command line of a sweep (arm_bringup.sweep.study), its one-line errors, resume hint and exit code."""
from __future__ import annotations

import signal
import sys
import threading
import time
from pathlib import Path

from arm_bringup.sweep.identity import FINAL_EXIT_CODES
from arm_bringup.sweep.study import load_sweep, run_sweep
from arm_common import scenarios
from arm_common.errors import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_NODE_FAILED


class TerminateAsInterrupt:
    """SIGTERM or SIGHUP outside the runs (starting the cluster, writing the summary) ends the sweep as Ctrl-C
    does, with its line of what was kept, instead of killing it without a word."""

    SIGNALS = (signal.SIGTERM, signal.SIGHUP)

    def __enter__(self):
        self.old = {}
        if threading.current_thread() is threading.main_thread():
            self.old = {s: signal.signal(s, self._handler) for s in self.SIGNALS}
        return self

    @staticmethod
    def _handler(signum, frame):
        raise KeyboardInterrupt

    def __exit__(self, *exc):
        for s, old in self.old.items():
            signal.signal(s, old)


def add_arguments(p) -> None:
    p.add_argument("name")
    p.add_argument("--jobs", type=int, help="runs at a time (default: the cores here, or the cluster's threads)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="passed to the study (and to every run)")
    p.add_argument("--out", help="directory for the summary (default bags/<sweep>_<time>)")
    p.add_argument("--results", help="directory for the runs, shared by the workers (default: --out); a sweep "
                                     "started again with the same one skips the runs already complete")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="an existing Dask cluster (default: an "
                                                                   "embedded one on this machine)")
    p.add_argument("--samples", type=int, help="samples of a sampling study (flex2-robustness)")
    p.add_argument("--seed", type=int, help="its random seed")
    p.add_argument("--no-plots", action="store_true")


def resume_command(args, out: Path, results: Path) -> str:
    parts = ["arm sweep", args.name, "--out", str(out)]
    if results != out:
        parts += ["--results", str(results)]
    for flag in ("jobs", "scheduler", "samples", "seed"):
        if getattr(args, flag) is not None:
            parts += [f"--{flag}", str(getattr(args, flag))]
    for pair in args.set or []:
        parts += ["--set", pair]
    if args.no_plots:
        parts.append("--no-plots")
    return " ".join(parts)


def chosen_sets(args) -> dict:
    """The `--set` pairs and the study's own options (`--samples`, `--seed`); ValueError for an option the study
    does not take (its `options`)."""
    for flag in ("jobs", "samples"):
        if getattr(args, flag) is not None and getattr(args, flag) < 1:
            raise ValueError(f"--{flag} {getattr(args, flag)} is invalid: allowed an integer of at least 1")
    sets = scenarios.parse_sets(args.set or [])
    options = {k: getattr(args, k) for k in ("samples", "seed") if getattr(args, k) is not None}
    refused = sorted(set(options) - set(getattr(load_sweep(args.name), "options", ())))
    if refused:
        raise ValueError(f"sweep {args.name!r} takes no --{refused[0]}")
    return {**sets, **options}


def cmd_sweep(args) -> int:
    """`arm sweep`: its exit code (0 done, 2 bad input, 4 a run failed, 130 interrupted)."""
    from arm_common.paths import bags_dir
    out = results = None
    try:
        sets = chosen_sets(args)
        out = Path(args.out) if args.out else bags_dir() / f"{args.name}_{time.strftime('%Y%m%d-%H%M%S')}"
        results = Path(args.results) if args.results else out
        with TerminateAsInterrupt():
            result = run_sweep(args.name, out, args.jobs, sets, plots=not args.no_plots,
                               progress=lambda line: print(line, file=sys.stderr, flush=True),
                               scheduler=args.scheduler, results=results)
    except (ValueError, FileNotFoundError) as err:
        print(f"arm sweep: error: {err}", file=sys.stderr)   # one line, as every arm command says it
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:   # before the runs, or while the summary was written (the runs had ended)
        if results is None:
            return EXIT_INTERRUPTED
        print(f"interrupted outside the runs: every finished run is kept in {results}; the same command skips "
              f"them and writes the summary: {resume_command(args, out, results)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(result.summary.read_text())
    if result.interrupted:
        kept = result.ledger.count("complete") + result.ledger.count("failed")
        print(f"interrupted: kept {kept} of {result.ledger.total} finished runs in {results}, summary in {out}; "
              f"resume with: {resume_command(args, out, results)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"sweep written to {out}", file=sys.stderr)
    return sweep_exit_code(result.ledger.entries)


def sweep_exit_code(entries: dict) -> int:
    """0 when every run completed or diverged (a diverged run, exit 3, is a result of the study: an unstable
    case), else 4 (a run failed)."""
    failed = [e for e in entries.values() if e["status"] == "failed" and e.get("exit_code") not in FINAL_EXIT_CODES]
    return EXIT_NODE_FAILED if failed else 0   # as `arm run` exits when a node fails
