"""`arm run SCENARIO [--set key=value ...] [--out DIR] [--no-plots] [--animation] [--watch]`: a scenario through
the stack (arm_bringup.scenario_run), with a progress bar, the way to watch it, and its report."""
from __future__ import annotations

import os
import re
import sys
import time
from pathlib import Path

from arm_common import scenarios
from arm_common.errors import EXIT_INTERRUPTED, Interrupted
from arm_bringup import scenario_run
from arm_bringup.run_folder import logs_of

PROGRESS = re.compile(rb"progress (\d+)/(\d+)")


class ProgressBar:
    """Progress from the simulator's `progress k/N` log lines: a bar on a terminal, else a line every few seconds."""

    LINE_EVERY_S = 5.0

    def __init__(self, stream=sys.stderr):
        self.stream = stream
        self.enabled = stream.isatty()
        self.last = None
        self.last_line = time.monotonic()

    def __call__(self, sim_log: Path):
        try:
            with open(sim_log, "rb") as f:
                f.seek(max(0, os.path.getsize(sim_log) - 200))
                hits = PROGRESS.findall(f.read())
        except OSError:
            return
        if not hits:
            return
        k, n = (int(v) for v in hits[-1])
        if (k, n) != self.last:
            self.last = (k, n)
            self.draw(k, n)

    def draw(self, k: int, n: int) -> None:
        frac = k / n if n else 0
        if self.enabled:
            self.stream.write(f"\r[{'#' * int(40 * frac):<40}] {100 * frac:5.1f} % step {k}/{n}")
            self.stream.flush()
        elif time.monotonic() - self.last_line >= self.LINE_EVERY_S:
            self.last_line = time.monotonic()
            print(f"progress: step {k}/{n} ({100 * frac:.1f} %)", file=self.stream, flush=True)

    def close(self, completed: bool = False):
        """completed: the run ended by itself, so the bar ends at 100 % (the last log line is up to 0.5 s old)."""
        if completed and self.last:
            n = self.last[1]
            self.last_line = 0.0
            self.draw(n, n)
        if self.enabled and self.last:
            self.stream.write("\n")


def parser():
    """`arm run`'s own parser (the command line's subparser has the same arguments)."""
    import argparse
    p = argparse.ArgumentParser(prog="arm run")
    add_arguments(p)
    return p


def add_arguments(r) -> None:
    r.add_argument("scenario")
    r.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario setting")
    r.add_argument("--out", help="bag directory to create (default bags/<scenario>_<time>...)")
    r.add_argument("--no-plots", action="store_true")
    r.add_argument("--animation", action="store_true", help="also write arm.gif, the arm moving (from /arm/markers)")
    r.add_argument("--watch", action="store_true", help="live view: step rate, errors, currents, driver counters")


def announce_domain(domain: int, watch: bool, watchers: list) -> None:
    print(f"ROS_DOMAIN_ID={domain}: watch it from another shell with `ROS_DOMAIN_ID={domain} "
          f"ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ros2 topic echo /joint_states` or `arm watch --domain "
          f"{domain}`", file=sys.stderr, flush=True)
    if watch:
        from arm_bringup.watch import Watcher
        watchers.append(Watcher(domain).start())


def cmd_run(args) -> int:
    prepared = scenario_run.prepare(args.scenario, scenarios.parse_sets(args.set or []), progress_every_s=0.5)
    scn = prepared.scenario
    out = Path(args.out) if args.out else scenario_run.default_out(scn)
    scenario_run.check_new(out)   # before a word of the run: the refusal is the one line
    print(f"running {scn.name} ({', '.join(f'{k}={v}' for k, v in scn.overrides.items()) or 'defaults'}) "
          f"-> {out}", file=sys.stderr)
    if prepared.viewer is not None:
        print(f"Foxglove: open ws://{prepared.viewer.params['host']}:{prepared.viewer.params['port']} (read only)",
              file=sys.stderr, flush=True)
    bar = ProgressBar()
    watchers: list = []
    try:
        run = scenario_run.launch_prepared(prepared, out, progress=None if args.watch else bar,
                                           on_domain=lambda d: announce_domain(d, args.watch, watchers))
    finally:
        for w in watchers:
            w.stop()
    bar.close(completed=run.exit_code == 0)
    if run.domain is None:   # the launcher refused the run before any process started
        print(f"error: {run.message}", file=sys.stderr)
        return run.exit_code
    return report_run(run, args)


def report_run(run: scenario_run.Run, args) -> int:
    out = run.out
    if run.exit_code == EXIT_INTERRUPTED:
        kept = (f"{run.states} states recorded, the bag closed with its summary: {out}; `arm analyze {out}` "
                "reads it" if run.states else f"no step was recorded (node logs in {logs_of(out)})")
        raise Interrupted(f"stopped during {run.phase}; {kept}; the same command starts the run again")
    print(f"stack: {run.message} (exit {run.exit_code}, ROS_DOMAIN_ID={run.domain}, {run.wall_s:.1f} s)",
          file=sys.stderr)
    if not run.states or run.exit_code == 2:
        # Nothing ran (a node refused its parameters, or the run ended before step 0): nothing to analyse.
        print(f"no step was recorded; node logs in {logs_of(out)}", file=sys.stderr)
        return run.exit_code or 1
    print(f"analysing the recording {out}...", file=sys.stderr, flush=True)
    run = scenario_run.analysed(run, plots=not args.no_plots)
    print(run.markdown)
    if args.animation:
        write_animation(out, out)
    print(f"recording and report: {out}", file=sys.stderr)
    return run.exit_code


def write_animation(recording: Path, folder: Path) -> None:
    from arm_analysis.animation import write_animation as write_gif
    gif = write_gif(recording, folder / "arm.gif")
    print(f"animation: {gif}" if gif else "no animation: the recording has no /arm/markers (display_hz = 0?)",
          file=sys.stderr)
