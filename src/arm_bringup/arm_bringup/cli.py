"""`arm`: run scenarios through the stack, analyse recordings, sweep studies, list what is installed.

    arm run SCENARIO [--set key=value ...] [--out DIR] [--watch]
    arm watch --domain N
    arm analyze PATH [--window T0 T1] [--json] [--out DIR]
    arm sweep NAME [--jobs N] [--set key=value ...] [--results DIR] [--scheduler tcp://HOST:PORT] [--samples N]
    arm bench [--scenario S] [--set key=value ...] [--json] [--duration S] [--repeat N]
    arm play BAG [--rate R] [--wait-for TOPIC ...] [--match-timeout S]
    arm reindex BAG
    arm info BAG
    arm list

Exit codes: 0 done, 1 internal error (traceback in the log file named), 2 bad input, 3 diverged, 4 a node
failed, 5 a recording fault, 130 interrupted.
"""
from __future__ import annotations

import argparse
import sys
import time
from importlib.metadata import entry_points
from pathlib import Path

from arm_analysis import report_writer
from arm_common import scenarios, system
from arm_common.errors import ArmError, run_guarded
from arm_bringup import run_command
from arm_bringup.run_command import write_animation
from arm_bringup.scenario_run import MAX_DOMAIN_ID, checked_domain
from arm_bringup.sweep import command as sweep_command
from arm_recording.reader_match import TIMEOUT_S

COMMANDS_GROUP = "arm.commands"   # subcommands of other packages: `arm bench` (arm_devtools)


def cmd_watch(args) -> int:
    from arm_bringup.watch import watch_domain
    return watch_domain(checked_domain(args.domain, "--domain"))


def cmd_analyze(args) -> int:
    from arm_analysis import analyze
    from arm_recording.recording_path import recording_files
    path = Path(args.path)
    recording_files(path)
    # Never over what `arm run` wrote: a folder of this analysis's own, inside the run (or --out).
    out = Path(args.out) if args.out else report_writer.default_out(path) / f"analysis_{time.strftime('%Y%m%d-%H%M%S')}"
    if out.exists():
        raise ArmError(f"{out} exists already: choose another --out")
    print(f"analysing {path}...", file=sys.stderr, flush=True)
    rep, module = analyze(path, tuple(args.window) if args.window else None, plots=not args.no_plots,
                          system_name=args.system, out=out)
    print(report_writer.dumps(rep) if args.json else module.markdown(rep))
    if args.animation:
        write_animation(path, out)
    print(f"report written to {out}", file=sys.stderr)
    return 0


def cmd_play(args) -> int:
    from arm_recording.player import play
    return play(Path(args.path), args.rate, tuple(args.wait_for), match_timeout_s=args.match_timeout)


def cmd_reindex(args) -> int:
    from arm_recording.reindex import reindex
    reason, complete = reindex(Path(args.path))
    print(f"{args.path}: " + (f"reindexed into {complete} (was truncated: {reason})" if complete
                              else "complete, nothing to do"))
    return 0


def cmd_info(args) -> int:
    from arm_recording.bag_summary import summarize, text
    from arm_recording.recording_path import recording_files
    recording_files(Path(args.path))   # a path that holds no recording: one line, exit 2
    print(text(summarize(args.path)))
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
    """The `arm` command line: its own subcommands, and those of other packages by name (they parse their own)."""
    p = argparse.ArgumentParser(prog="arm", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scenario through the distributed stack, record and analyse it")
    run_command.add_arguments(r)
    r.set_defaults(func=run_command.cmd_run)
    w = sub.add_parser("watch", help="live view of a running stack in ROS_DOMAIN_ID N")
    w.add_argument("--domain", required=True, help=f"the run's ROS_DOMAIN_ID, in [0, {MAX_DOMAIN_ID}]")
    w.set_defaults(func=cmd_watch)
    add_analyze(sub.add_parser("analyze", help="analyse a recording (bag directory or .mcap)"))
    sw = sub.add_parser("sweep", help="run a study's runs on Dask (resumable) and write one comparison")
    sweep_command.add_arguments(sw)
    sw.set_defaults(func=sweep_command.cmd_sweep)
    add_play(sub.add_parser("play", help="publish a recording's topics again with its /clock (as ros2 bag play)"))
    ri = sub.add_parser("reindex", help="make a killed recording complete again (rosbags, ros2 bag)")
    ri.add_argument("path")
    ri.set_defaults(func=cmd_reindex)
    inf = sub.add_parser("info", help="a recording on one screen: duration, topics, files, the run (as ros2 bag info)")
    inf.add_argument("path", help="a bag directory, a .mcap or a .db3")
    inf.set_defaults(func=cmd_info)
    li = sub.add_parser("list", help="list the systems, their scenarios and settings, and the sweeps")
    li.set_defaults(func=cmd_list)
    # Listed for --help; `main` hands them their own arguments (arm bench: arm_devtools).
    for name in installed_commands():
        sub.add_parser(name, help=f"arm {name} --help (a command of another package)", add_help=False)
    return p


def add_analyze(a) -> None:
    a.add_argument("path")
    a.add_argument("--window", nargs=2, type=float, metavar=("T0", "T1"),
                   help="the analysis window in simulated seconds [s] (default: the scenario's)")
    a.add_argument("--json", action="store_true")
    a.add_argument("--no-plots", action="store_true")
    a.add_argument("--animation", action="store_true", help="also write arm.gif, the arm moving (from /arm/markers)")
    a.add_argument("--out", help="folder for this analysis's report and plots (default: <bag>/analysis_<time>/)")
    a.add_argument("--system", choices=system.names(), help="when the recording does not say")
    a.set_defaults(func=cmd_analyze)


def add_play(pl) -> None:
    pl.add_argument("path", help="a bag directory or a .mcap file")
    pl.add_argument("--rate", type=float, default=1.0, help="simulated seconds per wall second (default 1)")
    pl.add_argument("--wait-for", metavar="TOPIC", action="append", default=[],
                    help="start once TOPIC has a subscriber (repeatable)")
    pl.add_argument("--match-timeout", metavar="S", type=float, default=TIMEOUT_S,
                    help=f"wait up to S seconds for the readers already there to match (default {TIMEOUT_S:g}; "
                         "0: start at once)")
    pl.set_defaults(func=cmd_play)


def installed_commands() -> dict:
    """The subcommands other packages add (`arm bench`), by name, not loaded."""
    return {ep.name: ep for ep in entry_points(group=COMMANDS_GROUP)}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    extra = installed_commands()
    if argv[:1] and argv[0] in extra:   # a command of another package parses its own arguments
        return run_guarded(argv[0], lambda: extra[argv[0]].load()(argv[1:]))
    args = parser().parse_args(argv)
    return run_guarded(args.command, lambda: args.func(args))


if __name__ == "__main__":
    sys.exit(main())
