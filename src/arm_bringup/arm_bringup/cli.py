"""`arm`: run scenarios through the stack, analyse recordings, sweep studies, list what is installed.

    arm run SCENARIO [--set key=value ...] [--out DIR] [--watch]
    arm watch --domain N
    arm analyze PATH [--window T0 T1] [--json] [--out DIR]
    arm sweep NAME [--jobs N] [--set key=value ...] [--results DIR] [--scheduler tcp://HOST:PORT] [--samples N]
    arm bench [--json] [--duration S] [--repeat N]
    arm play BAG [--rate R] [--wait-for TOPIC ...]
    arm reindex BAG
    arm list

Exit codes: 0 done, 1 internal error (traceback in the log file named), 2 bad input, 3 diverged, 4 a node
failed, 5 a recording fault, 130 interrupted.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import sys
import time
from pathlib import Path

from arm_analysis import report_writer
from arm_common import run_description, scenarios, system
from arm_common.paths import bags_dir
from arm_common.errors import EXIT_INTERRUPTED, ArmError, Interrupted, run_guarded
from arm_bringup.launcher import LaunchError, launch, layout_setting
from arm_bringup.foxglove_settings import bridge_spec
from arm_common.parameters import ParameterError

PROGRESS = re.compile(rb"progress (\d+)/(\d+)")


def default_out(scn: scenarios.Scenario) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    tag = "_".join(f"{k}-{v}" for k, v in sorted(scn.overrides.items()))
    name = f"{scn.name}_{stamp}" + (f"_{tag}" if tag else "")
    return bags_dir() / re.sub(r"[^A-Za-z0-9_.=-]+", "-", name)[:150]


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


def analyse_and_write(path: Path, window=None, plots=True, system_name: str | None = None, out: Path | None = None):
    """(report, its module): the analysis of the recording's system, written into `out` (None: the bag)."""
    from arm_analysis import load
    rec = load(path)
    if not rec.has("/joint_states"):   # a run that ended before step 0 (a node failed in its start-up)
        raise ArmError(f"{path}: no step was recorded (no /joint_states in the recording)")
    module = system.get(system_name or rec.system).load("report")
    return module.analyse_recording(rec, window, plots, out), module


MAX_DOMAIN_ID = 232   # Fast DDS: a higher ROS_DOMAIN_ID gives an RTPS port above 65535


def checked_domain(text: str, what: str) -> int:
    """A ROS_DOMAIN_ID given as `text` by `what`; ArmError (exit 2) outside [0, MAX_DOMAIN_ID]."""
    if not text.isdigit() or not 0 <= int(text) <= MAX_DOMAIN_ID:
        raise ArmError(f"{what} = {text!r} is invalid: allowed an integer in [0, {MAX_DOMAIN_ID}]")
    return int(text)


def cmd_watch(args) -> int:
    from arm_bringup.watch import watch_domain
    return watch_domain(checked_domain(args.domain, "--domain"))


def chosen_domain() -> int | None:
    """The user's ROS_DOMAIN_ID (ARM_ROS_DOMAIN_ID first), so that `ros2 topic echo` in their shell sees the
    run; None: pick a free one."""
    name = "ARM_ROS_DOMAIN_ID" if os.environ.get("ARM_ROS_DOMAIN_ID") else "ROS_DOMAIN_ID"
    text = os.environ.get(name, "").strip()
    if not text:
        return None
    return checked_domain(text, f"environment variable {name}")


def cmd_run(args) -> int:
    try:
        scn = scenarios.load(args.scenario).with_overrides(scenarios.parse_sets(args.set or []))
        # The sim carries the run's description into the recording; its progress feeds the bar twice a second.
        nodes = [dataclasses.replace(n, params={**n.params, "progress_every_s": 0.5}) if n.name == "sim" else n
                 for n in run_description.describe_run(system.resolve(scn.system, scn.settings), scn)]
        viewer = bridge_spec(scn.settings)   # foxglove=true: one more process, not a node of the run
    except (ValueError, FileNotFoundError, ParameterError) as err:
        raise ArmError(str(err)) from err
    domain = chosen_domain()
    out = Path(args.out) if args.out else default_out(scn)
    if out.exists():   # a finished run, or one still running (the launcher's claim refuses one not yet this far)
        raise ArmError(f"{out} exists already: choose another --out")
    out.parent.mkdir(parents=True, exist_ok=True)
    run_info = {"scenario": scn.name, "system": scn.system, "settings": scn.settings,
                "overrides": scn.overrides, "window": list(scn.window),
                "nodes": {n.name: n.params for n in nodes}}
    print(f"running {scn.name} ({', '.join(f'{k}={v}' for k, v in scn.overrides.items()) or 'defaults'}) "
          f"-> {out}", file=sys.stderr)
    bar = ProgressBar()
    watchers = []

    def on_domain(domain):
        print(f"ROS_DOMAIN_ID={domain}: watch it from another shell with `ROS_DOMAIN_ID={domain} "
              f"ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ros2 topic echo /joint_states` or `arm watch --domain "
              f"{domain}`", file=sys.stderr, flush=True)
        if args.watch:
            from arm_bringup.watch import Watcher
            watchers.append(Watcher(domain).start())
    try:
        layout = layout_setting(scn.settings)
        if viewer is not None:
            print(f"Foxglove: open ws://{viewer.params['host']}:{viewer.params['port']} (read only)",
                  file=sys.stderr, flush=True)
        launched = nodes if viewer is None else nodes[:-1] + [viewer] + nodes[-1:]   # the sim stays last
        result = launch(launched, out, run_info, progress=None if args.watch else bar, layout=layout,
                        domain=domain, on_domain=on_domain)
    except LaunchError as err:
        bar.close()
        print(f"error: {err}", file=sys.stderr)
        return err.exit_code
    finally:
        for w in watchers:
            w.stop()
    bar.close(completed=result.exit_code == 0)
    states = recorded_states(out)
    if result.exit_code == EXIT_INTERRUPTED:
        kept = (f"{states} states recorded, the bag closed with its summary: {out}; `arm analyze {out}` "
                "reads it" if states else f"no step was recorded (node logs in {logs_of(out)})")
        raise Interrupted(f"stopped during {result.phase}; {kept}; the same command starts the run again")
    print(f"stack: {result.message} (exit {result.exit_code}, ROS_DOMAIN_ID={result.domain}, "
          f"{result.wall_s:.1f} s)", file=sys.stderr)
    if not states or result.exit_code == 2:
        # Nothing ran (a node refused its parameters, or the run ended before step 0): nothing to analyse.
        print(f"no step was recorded; node logs in {logs_of(out)}", file=sys.stderr)
        return result.exit_code or 1
    print(f"analysing the recording {out}...", file=sys.stderr, flush=True)
    rep, module = analyse_and_write(out, plots=not args.no_plots, system_name=scn.system)
    print(module.markdown(rep))
    if args.animation:
        write_animation(out, out)
    print(f"recording and report: {out}", file=sys.stderr)
    return result.exit_code


def recorded_states(bag: Path) -> int:
    """How many /joint_states the bag's metadata.yaml counts (0: no bag, or no step recorded)."""
    import yaml
    try:
        meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        return sum(t["message_count"] for t in meta["topics_with_message_count"]
                   if t["topic_metadata"]["name"] == "/joint_states")
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return 0


def logs_of(out: Path) -> Path:
    """The node logs of a run: inside the bag, or in the run's work folder when no bag was made."""
    return out / "run" / "logs" if (out / "run").exists() else out.parent / f".{out.name}.run" / "logs"


def cmd_analyze(args) -> int:
    from arm_recording.recording_path import recording_files
    path = Path(args.path)
    recording_files(path)
    # Never over what `arm run` wrote: a folder of this analysis's own, inside the run (or --out).
    out = Path(args.out) if args.out else report_writer.default_out(path) / f"analysis_{time.strftime('%Y%m%d-%H%M%S')}"
    if out.exists():
        raise ArmError(f"{out} exists already: choose another --out")
    print(f"analysing {path}...", file=sys.stderr, flush=True)
    rep, module = analyse_and_write(path, tuple(args.window) if args.window else None,
                                    plots=not args.no_plots, system_name=args.system, out=out)
    print(report_writer.dumps(rep) if args.json else module.markdown(rep))
    if args.animation:
        write_animation(path, out)
    print(f"report written to {out}", file=sys.stderr)
    return 0


def cmd_sweep(args) -> int:
    from arm_bringup.sweep import cmd_sweep as sweep_command   # the runs go to Dask (arm_bringup/sweep.py)
    return sweep_command(args)


def write_animation(recording: Path, folder: Path) -> None:
    from arm_analysis.animation import write_animation as write_gif
    gif = write_gif(recording, folder / "arm.gif")
    print(f"animation: {gif}" if gif else "no animation: the recording has no /arm/markers (display_hz = 0?)",
          file=sys.stderr)


def cmd_play(args) -> int:
    from arm_recording.player import play
    return play(Path(args.path), args.rate, tuple(args.wait_for))


def cmd_reindex(args) -> int:
    from arm_recording.reindex import reindex
    reason, complete = reindex(Path(args.path))
    print(f"{args.path}: " + (f"reindexed into {complete} (was truncated: {reason})" if complete
                              else "complete, nothing to do"))
    return 0


def cmd_list(args) -> int:
    print("systems (the arm.systems entry points):")
    for s in system.registry().values():
        print(f"  {s.name:8s} {s.description}")
    print("\nscenarios (arm run NAME; every setting: docs/parameters.md):")
    for scn in scenarios.available():
        keys = ", ".join(f"{k}={v}" for k, v in scn.settings.items())
        print(f"{scn.name:18s} {scn.description}\n{'':18s} settings: {keys}")
    print("\nsweeps (arm sweep NAME): " + ", ".join(system.sweeps()))
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="arm", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scenario through the distributed stack, record and analyse it")
    r.add_argument("scenario")
    r.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario setting")
    r.add_argument("--out", help="bag directory to create (default bags/<scenario>_<time>...)")
    r.add_argument("--no-plots", action="store_true")
    r.add_argument("--animation", action="store_true", help="also write arm.gif, the arm moving (from /arm/markers)")
    r.add_argument("--watch", action="store_true", help="live view: step rate, errors, currents, driver counters")
    r.set_defaults(func=cmd_run)
    w = sub.add_parser("watch", help="live view of a running stack in ROS_DOMAIN_ID N")
    w.add_argument("--domain", required=True, help=f"the run's ROS_DOMAIN_ID, in [0, {MAX_DOMAIN_ID}]")
    w.set_defaults(func=cmd_watch)
    a = sub.add_parser("analyze", help="analyse a recording (bag directory or .mcap)")
    a.add_argument("path")
    a.add_argument("--window", nargs=2, type=float, metavar=("T0", "T1"),
                   help="the analysis window in simulated seconds [s] (default: the scenario's)")
    a.add_argument("--json", action="store_true")
    a.add_argument("--no-plots", action="store_true")
    a.add_argument("--animation", action="store_true", help="also write arm.gif, the arm moving (from /arm/markers)")
    a.add_argument("--out", help="folder for this analysis's report and plots (default: <bag>/analysis_<time>/)")
    a.add_argument("--system", choices=system.names(), help="when the recording does not say")
    a.set_defaults(func=cmd_analyze)
    from arm_bringup.sweep import add_arguments as sweep_arguments
    sw = sub.add_parser("sweep", help="run a study's runs on Dask (resumable) and write one comparison")
    sweep_arguments(sw)
    sw.set_defaults(func=cmd_sweep)
    pl = sub.add_parser("play", help="publish a recording's topics again with its /clock (as ros2 bag play)")
    pl.add_argument("path", help="a bag directory or a .mcap file")
    pl.add_argument("--rate", type=float, default=1.0, help="simulated seconds per wall second (default 1)")
    pl.add_argument("--wait-for", metavar="TOPIC", action="append", default=[],
                    help="start once TOPIC has a subscriber (repeatable)")
    pl.set_defaults(func=cmd_play)
    ri = sub.add_parser("reindex", help="make a killed recording complete again (rosbags, ros2 bag)")
    ri.add_argument("path")
    ri.set_defaults(func=cmd_reindex)
    li = sub.add_parser("list", help="list the systems, their scenarios and settings, and the sweeps")
    li.set_defaults(func=cmd_list)
    # Listed here for --help; `main` hands `arm bench ...` to arm_bringup.bench with its own options.
    sub.add_parser("bench", help="steps/s of every layout against the middleware's ceiling, RSS, analysis cost "
                                 "(arm bench --help)", add_help=False)
    return p


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["bench"]:   # its own options (arm_bringup/bench.py)
        from arm_bringup.bench import main as bench_main
        return run_guarded("bench", lambda: bench_main(argv[1:]))
    args = parser().parse_args(argv)
    return run_guarded(args.command, lambda: args.func(args))


if __name__ == "__main__":
    sys.exit(main())
