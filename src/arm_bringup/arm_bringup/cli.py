"""`arm`: run scenarios through the distributed stack, analyse recordings, list scenarios.

    arm run SCENARIO [--set key=value ...] [--out DIR] [--watch]
    arm watch --domain N
    arm analyze PATH [--window T0 T1] [--json]
    arm sweep NAME [--jobs N] [--set key=value ...]
    arm bench [--json] [--duration S] [--repeat N]
    arm list
"""
from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time
from pathlib import Path

from arm_common import scenarios, system
from arm_common.paths import bags_dir
from arm_bringup.launcher import LaunchError, launch
from arm_common.parameters import ParameterError

PROGRESS = re.compile(rb"progress (\d+)/(\d+)")


def default_out(scn: scenarios.Scenario) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    tag = "_".join(f"{k}-{v}" for k, v in sorted(scn.overrides.items()))
    name = f"{scn.name}_{stamp}" + (f"_{tag}" if tag else "")
    return bags_dir() / re.sub(r"[^A-Za-z0-9_.=-]+", "-", name)[:150]


class ProgressBar:
    """A one-line progress bar from the simulator's `progress k/N` log lines (stderr, not on pipes)."""

    def __init__(self, stream=sys.stderr):
        self.stream = stream
        self.enabled = stream.isatty()
        self.last = None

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
        if (k, n) == self.last:
            return
        self.last = (k, n)
        frac = k / n if n else 0
        bar = "#" * int(40 * frac)
        text = f"\r[{bar:<40}] {100 * frac:5.1f} % step {k}/{n}"
        if self.enabled:
            self.stream.write(text)
            self.stream.flush()

    def close(self):
        if self.enabled and self.last:
            self.stream.write("\n")


def analyse_and_write(path: Path, window=None, plots=True, system_name: str | None = None):
    """(report, its module): the analysis of the recording's system, written next to it."""
    if system_name is None:
        from arm_analysis.detect import detect_recording
        system_name = detect_recording(path)
    module = system.get(system_name).load("report")
    return module.analyse_recording(path, window, plots), module


def cmd_run(args) -> int:
    try:
        scn = scenarios.load(args.scenario).with_overrides(scenarios.parse_sets(args.set or []))
        nodes = system.resolve(scn.system, scn.settings)
    except (ValueError, FileNotFoundError, ParameterError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else default_out(scn)
    out.parent.mkdir(parents=True, exist_ok=True)
    run_info = {"scenario": scn.name, "system": scn.system, "settings": scn.settings,
                "overrides": scn.overrides, "window": list(scn.window),
                "nodes": {n.name: n.params for n in nodes}}
    print(f"running {scn.name} ({', '.join(f'{k}={v}' for k, v in scn.overrides.items()) or 'defaults'}) "
          f"-> {out}", file=sys.stderr)
    bar = ProgressBar()
    watchers = []

    def start_watch(domain):
        from arm_bringup.watch import Watcher
        watchers.append(Watcher(domain).start())
    try:
        compose = scn.settings.get("compose", False)
        if not isinstance(compose, bool):
            raise LaunchError(f"setting 'compose' = {compose!r} is invalid: allowed true or false", 2)
        domain = int(os.environ["ARM_ROS_DOMAIN_ID"]) if os.environ.get("ARM_ROS_DOMAIN_ID") else None
        result = launch(nodes, out, run_info, progress=None if args.watch else bar, compose=compose, domain=domain,
                        on_domain=start_watch if args.watch else None)
    except LaunchError as err:
        bar.close()
        print(f"error: {err}", file=sys.stderr)
        return err.exit_code
    finally:
        for w in watchers:
            w.stop()
    bar.close()
    print(f"stack: {result.message} (exit {result.exit_code}, ROS_DOMAIN_ID={result.domain}, "
          f"{result.wall_s:.1f} s)", file=sys.stderr)
    if not (out / "metadata.yaml").exists():
        print(f"error: no recording was written; node logs in {out.parent}", file=sys.stderr)
        return result.exit_code or 1
    rep, module = analyse_and_write(out, plots=not args.no_plots, system_name=scn.system)
    print(module.markdown(rep))
    print(f"recording and report: {out}", file=sys.stderr)
    return result.exit_code


def cmd_analyze(args) -> int:
    path = Path(args.path)
    if not path.exists():
        print(f"error: {path} does not exist", file=sys.stderr)
        return 2
    rep, module = analyse_and_write(path, tuple(args.window) if args.window else None,
                                    plots=not args.no_plots, system_name=args.system)
    if args.json:
        print(json.dumps(rep, indent=2, default=float))
    else:
        print(module.markdown(rep))
    return 0


def cmd_sweep(args) -> int:
    from arm_bringup.sweep import run_sweep
    try:
        sets = scenarios.parse_sets(args.set or [])
        out = Path(args.out) if args.out else bags_dir() / f"{args.name}_{time.strftime('%Y%m%d-%H%M%S')}"
        summary, failures = run_sweep(args.name, out, args.jobs, sets, plots=not args.no_plots,
                                      progress=lambda line: print(line, file=sys.stderr))
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(summary.read_text())
    print(f"sweep written to {out}", file=sys.stderr)
    return 1 if failures else 0


def cmd_reindex(args) -> int:
    from arm_recording.reindex import reindex
    reason = reindex(Path(args.path))
    print(f"{args.path}: " + (f"reindexed (was truncated: {reason})" if reason else "complete, nothing to do"))
    return 0


def cmd_list(args) -> int:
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
    r.add_argument("--watch", action="store_true", help="live view: step rate, errors, currents, driver counters")
    r.set_defaults(func=cmd_run)
    w = sub.add_parser("watch", help="live view of a running stack in ROS_DOMAIN_ID N")
    w.add_argument("--domain", type=int, required=True)
    w.set_defaults(func=lambda a: __import__("arm_bringup.watch", fromlist=["watch_domain"]).watch_domain(a.domain))
    a = sub.add_parser("analyze", help="analyse a recording (bag directory or .mcap)")
    a.add_argument("path")
    a.add_argument("--window", nargs=2, type=float, metavar=("T0", "T1"))
    a.add_argument("--json", action="store_true")
    a.add_argument("--no-plots", action="store_true")
    a.add_argument("--system", choices=system.names(), help="when the recording does not say")
    a.set_defaults(func=cmd_analyze)
    sw = sub.add_parser("sweep", help="run a set of scenarios in parallel and write one comparison")
    sw.add_argument("name")
    sw.add_argument("--jobs", type=int, help="runs at a time (default: the number of cores)")
    sw.add_argument("--set", action="append", metavar="KEY=VALUE", help="passed to every run")
    sw.add_argument("--out", help="directory for the runs and the summary")
    sw.add_argument("--no-plots", action="store_true")
    sw.set_defaults(func=cmd_sweep)
    ri = sub.add_parser("reindex", help="make a killed recording complete again (rosbags, ros2 bag)")
    ri.add_argument("path")
    ri.set_defaults(func=cmd_reindex)
    li = sub.add_parser("list", help="list scenarios")
    li.set_defaults(func=cmd_list)
    return p


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["bench"]:   # its own options (arm_bringup/bench.py)
        from arm_bringup.bench import main as bench_main
        return bench_main(argv[1:])
    args = parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
