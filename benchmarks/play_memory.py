"""`arm play`'s peak memory against the length of the recording: each bag played at full speed (--rate 1e6, no wait
for readers) for at most --seconds of wall time, then stopped with Ctrl-C; the kernel's account of that process
(wait4's ru_maxrss) is its peak resident memory. Figures, never pass/fail. Run:

    eval "$(./arm env)"; python benchmarks/play_memory.py BAG [BAG ...] [--seconds 60] [--record]

With --record the figures go to docs/results/play-memory.json for the results page.
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from arm_bringup.launcher import DomainLease
from arm_devtools import results_page
from arm_recording.bag_summary import summarize


def play_accounted(bag: Path, seconds: float) -> dict:
    """One play of `bag`: its wall time, whether it played to the end, its last line and its peak memory."""
    lease = DomainLease()
    env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "play", str(bag), "--rate", "1000000",
                             "--match-timeout", "0"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)
    pid, status, usage = os.wait4(proc.pid, os.WNOHANG)   # reaped here, with its account, never by Popen
    while pid == 0 and time.monotonic() - t0 < seconds:
        time.sleep(0.05)
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
    if pid == 0:
        proc.send_signal(signal.SIGINT)
        _, status, usage = os.wait4(proc.pid, 0)
    wall_s = time.monotonic() - t0
    stderr = proc.stderr.read()
    proc.returncode = os.waitstatus_to_exitcode(status)
    lease.release()
    summary = summarize(bag)
    first, last = summary.sim_span_ns or (0, 0)
    return {"bag": str(bag), "bag_mb": round(summary.size / 2**20, 1), "messages": summary.whole.count,
            "simulated_s": round((last - first) / 1e9, 1), "wall_s": round(wall_s, 1),
            "played_to_the_end": proc.returncode == 0, "exit_code": proc.returncode,
            "last_line": (stderr.strip().splitlines() or [""])[-1], "peak_rss_mb": round(usage.ru_maxrss / 1024, 1)}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("bags", nargs="+", type=Path)
    p.add_argument("--seconds", type=float, default=60.0, help="wall seconds of play at most, per bag")
    p.add_argument("--record", action="store_true", help="write docs/results/play-memory.json")
    a = p.parse_args(argv)
    root = Path(__file__).resolve().parents[1]
    conditions = results_page.start("python benchmarks/play_memory.py " + " ".join(argv or sys.argv[1:]), root)
    plays = [play_accounted(bag, a.seconds) for bag in a.bags]
    for r in plays:
        how_far = "to the end" if r["played_to_the_end"] else f"for {r['wall_s']} s, then stopped"
        print(f"{r['bag']}: {r['bag_mb']} MB, {r['messages']} messages, {r['simulated_s']} s simulated; played {how_far} "
              f"(exit {r['exit_code']}): peak resident {r['peak_rss_mb']} MB")
    if a.record:
        print(results_page.write_result(root / "docs" / "results", "play-memory", conditions, {"plays": plays}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
