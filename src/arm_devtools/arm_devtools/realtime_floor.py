"""The machine's own real-time floor: how late a thread that does nothing but wake up at 1 kHz is woken. Run:
    eval "$(./arm env)"; python -m arm_devtools.realtime_floor [--seconds 20] [--Ts 0.001] [--rounds 2]

The yardstick of the real-time figures, as middleware_floor.py is of the lockstep ones: a stack cannot hold
its period better than an empty loop on the same machine. Each loop is the sim's own clock thread
(`arm_sim.realtime_clock.TickClock`) with every measure `arm bench` gives the sim (SCHED_FIFO 80, CPU 1 or `--cpu`, the
garbage collector off, the switch interval at Ts/10); its tick only notes how long after its deadline it
runs: the operating system's wake-up, the virtual CPU's own stalls, and the interpreter's lock (GIL) when
another thread holds it. Two loops, interleaved over the rounds:
- alone: the process has no other thread;
- beside Python: another thread of the process runs pure Python without a pause, as the executor thread
  of a busy composed run can (the tick then waits for the GIL as long as the switch interval lets it).

It prints, for each, the wake-up lateness's percentiles and how many ticks came later than 0.25, 0.5 and 1
period: a tick woken later than the slack its step leaves makes that step's command too late, whatever the
stack does. Figures only, never pass/fail; `--json` prints them as one object.
"""
from __future__ import annotations

import argparse
import contextlib
import gc
import json
import sys
import threading
import time

import numpy as np

from arm_devtools.bench_runs import REALTIME_MEASURES
from arm_sim.realtime_clock import TickClock, switch_interval_for

PRIORITY, CPU = REALTIME_MEASURES["realtime_priority"], REALTIME_MEASURES["realtime_cpu"]
THRESHOLDS = (0.25, 0.5, 1.0)    # lateness counted above these fractions of the period


class BusyPython:
    """While open (`with`), another thread runs pure Python without a pause: it gives up the GIL only when the
    switch interval asks, as the executor thread of a busy composed run can."""

    def __enter__(self):
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()
        return self

    def _spin(self) -> None:
        while not self._stop.is_set():   # the loop itself is the work: bytecode, never a blocking call
            pass

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()


def wake_lateness(seconds: float, Ts: float, beside_python: bool, cpu: int = CPU) -> tuple[np.ndarray, list[str]]:
    """Every tick's lateness (s) of one loop of `seconds`, and what the machine refused of the measures."""
    late = np.empty(int(round(seconds / Ts)))
    done = threading.Event()
    count = 0
    refused: list[str] = []

    def on_tick():
        nonlocal count
        late[count] = time.monotonic() - clock.deadline
        count += 1
        if count == late.size:
            done.set()
            return None
        return clock.deadline + Ts   # past already (a stall): the clock skips to the grid's next one ahead

    with BusyPython() if beside_python else contextlib.nullcontext():
        gc.disable()
        try:
            clock = TickClock(on_tick, Ts, priority=PRIORITY, cpu=cpu, switch_interval_s=switch_interval_for(Ts),
                              on_refused=refused.append)
            clock.start(time.monotonic() + 0.05)
            done.wait(seconds * 4 + 5)
            clock.stop()
        finally:
            gc.enable()
    return late[:count], refused


def summary(late: np.ndarray, Ts: float) -> dict:
    """The lateness's percentiles (ms) and the ticks later than each threshold (fractions of Ts)."""
    return {"ticks": int(late.size),
            "late_ms": {name: round(1e3 * float(np.percentile(late, q)), 4)
                        for name, q in (("p50", 50), ("p99", 99), ("p99.9", 99.9), ("max", 100))},
            "later_than": {f"{t:g} Ts": int(np.count_nonzero(late > t * Ts)) for t in THRESHOLDS}}


def measure(seconds: float, Ts: float, rounds: int, cpu: int) -> tuple[dict, list[str]]:
    """Both loops, interleaved over the rounds: (name -> each round's summary, what the machine refused)."""
    runs: dict[str, list[dict]] = {"alone": [], "beside Python": []}
    refusals: set[str] = set()
    for _ in range(rounds):
        for name in runs:
            late, refused = wake_lateness(seconds, Ts, beside_python=name == "beside Python", cpu=cpu)
            runs[name].append(summary(late, Ts))
            refusals.update(refused)
    return runs, sorted(refusals)


def text(runs: dict, refused: list[str], seconds: float, Ts: float, cpu: int) -> list[str]:
    """The figures as the terminal shows them."""
    lines = [f"wake-up lateness of an empty 1/Ts loop on CPU {cpu}, Ts = {1e3 * Ts:g} ms, {seconds:g} s a run"]
    lines += [f"  (the machine refused: {sentence})" for sentence in refused]
    for name, figures in runs.items():
        for f in figures:
            counts = ", ".join(f"> {k}: {n}" for k, n in f["later_than"].items())
            pct = ", ".join(f"{k} {v:.3f}" for k, v in f["late_ms"].items())
            lines.append(f"  {name:14s} {pct} ms; ticks {counts} (of {f['ticks']})")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--Ts", type=float, default=0.001)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--cpu", type=int, default=CPU, help="the CPU the loop is pinned to (the sim's: 1)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    runs, refused = measure(a.seconds, a.Ts, a.rounds, a.cpu)
    if a.json:
        print(json.dumps({"Ts": a.Ts, "seconds": a.seconds, "cpu": a.cpu, "refused": refused, "runs": runs}))
    else:
        print("\n".join(text(runs, refused, a.seconds, a.Ts, a.cpu)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
