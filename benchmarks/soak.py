"""A long run and what it costs: every process's resident memory over time, the bag's size, then `arm analyze`'s
time and peak memory. Figures, never pass/fail (tests/integration/test_soak.py runs a short one and bounds the
growth of every process). Run:

    eval "$(./arm env)"; python benchmarks/soak.py [--duration 3600] [--every 30] [--layout composed]
                                                    [--set max_bag_size=200000000] [--json] [--out DIR]
                                                    [--record]   # into docs/results/soak-<duration>s.json

flex2-point, lockstep, for --duration simulated seconds, in --layout (composed: one process, the stack's fastest;
distributed: a process a node, each measured). Every --every wall seconds it reads the resident memory (VmRSS,
/proc) of each process of the run, from the pids the launcher writes (run/pids.json), and of `arm run` itself
(the launcher, which analyses the run once it has ended), and the size of the bag on disk. After the run,
`arm analyze --json --no-plots` of the recording, with the kernel's account of that child
(wait4's ru_maxrss: its peak resident memory).

Growth is stated per process as its resident memory at the last sample minus that at the first sample past a
third of the run (start-up, imports and the first allocations are over by then) [MB].
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from arm_devtools import results_page


def rss_mb(pid: int) -> float | None:
    """VmRSS of a live process [MB], None once it has ended."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


def folder_mb(path: Path) -> float:
    """The size of the files under `path` [MB] (the bag: its .mcap files and metadata.yaml)."""
    return sum(f.stat().st_size for f in path.glob("*") if f.is_file()) / 2**20 if path.exists() else 0.0


def arm(args: list[str], **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", *args], **kwargs)


def pids_of(bag: Path) -> dict:
    """The run's processes by name, from the launcher's pids.json (beside the bag while it runs)."""
    for folder in (bag.parent / f".{bag.name}.run", bag / "run"):
        try:
            return json.loads((folder / "pids.json").read_text())
        except (OSError, ValueError):   # not there yet, or being written
            continue
    return {}


def run_sampled(bag: Path, duration: float, every: float, layout: str, sets: list[str]) -> dict:
    """The run, with a sample of every process's memory and the bag's size every `every` wall seconds."""
    argv = ["run", "flex2-point", "--set", f"duration={duration}", "--set", f"layout={layout}", "--no-plots",
            "--out", str(bag)] + [a for s in sets for a in ("--set", s)]
    t0 = time.monotonic()
    proc = arm(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    samples, pids = [], {}
    while proc.poll() is None:
        time.sleep(every)
        pids = pids_of(bag) or pids
        memory = {name: rss_mb(pid) for name, pid in pids.items()}
        if any(v is not None for v in memory.values()):   # the launcher while the run lives: then it analyses
            memory["arm run"] = rss_mb(proc.pid)
        samples.append({"wall_s": round(time.monotonic() - t0, 2), "bag_mb": round(folder_mb(bag), 2),
                        "rss_mb": memory})
    _, stderr = proc.communicate()
    return {"exit_code": proc.returncode, "run_wall_s": round(time.monotonic() - t0, 1), "samples": samples,
            "last_line": (stderr.strip().splitlines() or [""])[-1]}


def analyse_accounted(bag: Path) -> dict:
    """`arm analyze` of the bag: exit code, wall time [s] and peak resident memory [MB] of that one child."""
    t0 = time.monotonic()
    proc = arm(["analyze", str(bag), "--json", "--no-plots", "--out", str(bag.parent / f"{bag.name}_analysis")],
               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    return {"exit_code": os.waitstatus_to_exitcode(status), "wall_s": round(time.monotonic() - t0, 2),
            "peak_rss_mb": round(usage.ru_maxrss / 1024, 1)}


def growth(samples: list[dict]) -> dict:
    """{process: (its RSS at the first sample past a third of the run, at the last sample) [MB]} of the processes
    seen alive at two samples or more."""
    names = sorted({n for s in samples for n in s["rss_mb"]})
    out = {}
    for name in names:
        alive = [(s["wall_s"], s["rss_mb"][name]) for s in samples if s["rss_mb"].get(name) is not None]
        if len(alive) < 2:
            continue
        third = alive[0][0] + (alive[-1][0] - alive[0][0]) / 3
        settled = next(v for t, v in alive if t >= third)
        out[name] = (settled, alive[-1][1])
    return out


def soak(duration: float, every: float, layout: str, sets: list[str], out: Path) -> dict:
    bag = out / "soak"
    result = {"duration_s": duration, "layout": layout, "settings": sets,
              **run_sampled(bag, duration, every, layout, sets)}
    result["bag_mb"] = round(folder_mb(bag), 2)
    result["bag_files"] = len(list(bag.glob("*.mcap")))
    result["growth_mb"] = growth(result["samples"])
    result["analysis"] = analyse_accounted(bag)
    return result


def table(result: dict) -> str:
    names = sorted({n for s in result["samples"] for n in s["rss_mb"]})
    lines = [f"flex2-point {result['layout']}, {result['duration_s']:g} s simulated in {result['run_wall_s']:g} s "
             f"wall (exit {result['exit_code']}); bag {result['bag_mb']:g} MB in {result['bag_files']} file(s)"
             + (f"; {' '.join(result['settings'])}" if result["settings"] else "")
             + (f"\nits last line: {result['last_line']}" if result["exit_code"] else ""), "",
             "| wall [s] | " + " | ".join(f"{n} [MB]" for n in names) + " | bag [MB] |",
             "|---|" + "---|" * len(names) + "---|"]
    for s in result["samples"]:
        cells = ["–" if s["rss_mb"].get(n) is None else f"{s['rss_mb'][n]:.1f}" for n in names]
        lines.append(f"| {s['wall_s']:g} | " + " | ".join(cells) + f" | {s['bag_mb']:g} |")
    lines += ["", "growth from a third of the run to its end: " + ", ".join(
        f"{n} {a:.1f} → {b:.1f} MB ({b - a:+.1f})" for n, (a, b) in result["growth_mb"].items())]
    a = result["analysis"]
    lines += [f"arm analyze: exit {a['exit_code']}, {a['wall_s']:g} s, peak resident {a['peak_rss_mb']:g} MB"]
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=3600.0, help="simulated seconds (default an hour)")
    p.add_argument("--every", type=float, default=30.0, help="wall seconds between samples")
    p.add_argument("--layout", default="composed", help="composed (default) or distributed, or any layout")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="more settings of the run")
    p.add_argument("--json", action="store_true")
    p.add_argument("--out", type=Path, help="folder for the bag (default: a temporary one, removed)")
    p.add_argument("--record", action="store_true",
                   help="write the figures to docs/results/soak-<duration>s.json for the results page")
    a = p.parse_args(argv)
    root = Path(__file__).resolve().parents[1]
    conditions = results_page.start("python benchmarks/soak.py " + " ".join(argv or sys.argv[1:]), root)
    with tempfile.TemporaryDirectory(prefix="arm-soak-") as scratch:
        result = soak(a.duration, a.every, a.layout, a.set, a.out or Path(scratch))
    print(json.dumps(result) if a.json else table(result))
    if a.record:
        print(results_page.write_result(root / "docs" / "results", results_page.soak_name(a.duration), conditions,
                                       result))
    return 0 if result["exit_code"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
