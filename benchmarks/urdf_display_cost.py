"""What the 3D view of an arm from its URDF (its visuals as markers, arm_urdf.geometry and arm_sim.marker_cdr)
costs the sim, as its steps per second with the view and without it, in one process, interleaved.

    eval "$(./arm env)"; python benchmarks/urdf_display_cost.py [--steps 330] [--rounds 15] [--urdf flex2 rrr panda]
                                                            [--stack PAIRS]

Per arm and round, two blocks of `steps` sim steps, one without the view and one with it, in turns, timed in
the process's CPU time: a step is
the plant's step and its /joint_states bytes; with the view, each step also reads a reference's stamp and every
round(1/(display_hz·Ts)) steps a frame is drawn as the sim draws it (the figure from the forward kinematics,
the arm's MarkerArray with its solids, the ghost's, the current and error bytes). Prints each block's steps/s
and the ratio with/without (median and range over the rounds), then the median cost of one step, one frame and
one stamp read and the ratio they imply: figures, never pass/fail (the middleware's own cost per step, which a
lockstep run adds to both, is in neither). `--stack PAIRS` adds the whole stack's view: PAIRS pairs of 1 s
`urdf-hold` runs of rrr in the composed layout, without and with the view in turns, and their steps/s.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from arm_common import cdr, messages, system
from arm_common.motor_law import MotorLaw
from arm_common.parameters import validate
from arm_sim.display_frames import FramePairing, display_every
from arm_sim.marker_cdr import arm_markers, ghost_markers
from arm_sim.parameters import sim_schema
from arm_sim.sim_loop import SimLoop

DISPLAY_HZ = 30.0


class Bench:
    """One arm's sim loop, stepped at rest (zero currents: a steady cost per step), with or without its view."""

    def __init__(self, urdf: str):
        self.c = validate(sim_schema("urdf"), {"system": "urdf", "urdf": urdf, "Ts": 0.001, "command": "zoh"})
        arm = system.get("urdf")
        self.loop = SimLoop(arm.make_plant(self.c), self.c)
        plant = self.loop.plant
        self.law = MotorLaw(current=np.zeros(len(plant.motor_names)))
        self.figure_of = arm.figure_function(self.c)
        self.every = display_every(DISPLAY_HZ, self.c["Ts"])
        position = plant.measure(self.loop.x, self.law.current)[0]
        self.size = self.figure_of(position).reach
        self.reference = cdr.encode_trajectory(0, plant.joint_names, position, np.zeros(len(position)))
        self.shapes = len(self.figure_of(position).shapes)

    def step(self, k: int) -> None:
        plant, loop = self.loop.plant, self.loop
        position, velocity, effort = plant.measure(loop.x, self.law.current)
        messages.joint_state(k, plant.joint_names, position, velocity, effort)
        loop.x = plant.step(loop.x, self.law)

    def frame(self, k: int, pairing: FramePairing) -> None:
        plant = self.loop.plant
        position, velocity, _ = plant.measure(self.loop.x, self.law.current)
        arm_markers(self.figure_of(position), k, self.size)
        messages.joint_state(k, plant.motor_names, effort=self.law.current)
        pairing.state(k, position, velocity)
        x_ref, e, de = pairing.reference(k, plant.joint_names, position, np.zeros(len(position)))
        ghost_markers(self.figure_of(x_ref), k, self.size)
        messages.joint_state(k, plant.joint_names, e, de)

    def steps_per_s(self, steps: int, shown: bool) -> float:
        """Steps per second of CPU time of this process (another process's load on the machine is not in it)."""
        pairing = FramePairing(self.loop.plant.joint_names)
        t0 = time.process_time()
        for k in range(steps):
            self.step(k)
            if shown:
                cdr.stamp_of(self.reference)
                if k % self.every == 0:
                    self.frame(k, pairing)
        return steps / (time.process_time() - t0)

    def median_us(self, call, n: int) -> float:
        """The median of n timed calls [µs]: robust to a call that another process preempted."""
        times = []
        for k in range(n):
            t0 = time.perf_counter()
            call(k)
            times.append(time.perf_counter() - t0)
        return 1e6 * statistics.median(times)


def measure(urdf: str, steps: int, rounds: int) -> None:
    bench = Bench(urdf)
    bench.steps_per_s(bench.every * 3, True)                  # warm: first calls, caches
    print(f"{urdf}: {len(bench.loop.plant.joint_names)} joints, {bench.shapes} solids, a frame every "
          f"{bench.every} steps")
    without, with_view = [], []
    for _ in range(rounds):                                   # interleaved: without, with, without, ...
        without.append(bench.steps_per_s(steps, False))
        with_view.append(bench.steps_per_s(steps, True))
    ratios = [b / a for a, b in zip(without, with_view)]
    print(f"  {rounds} rounds of {steps} steps each way: median {statistics.median(without):.0f} steps/s without "
          f"the view, {statistics.median(with_view):.0f} with it; ratio with/without: median "
          f"{statistics.median(ratios):.3f} (rounds from {min(ratios):.3f} to {max(ratios):.3f})")
    pairing = FramePairing(bench.loop.plant.joint_names)
    step_us, frame_us = bench.median_us(bench.step, 500), bench.median_us(lambda k: bench.frame(k, pairing), 200)
    stamp_us = bench.median_us(lambda k: cdr.stamp_of(bench.reference), 500)
    share = frame_us / bench.every + stamp_us
    print(f"  median per call: a step {step_us:.1f} µs, a frame {frame_us:.1f} µs, a reference's stamp "
          f"{stamp_us:.2f} µs: the view {share:.1f} µs a step, a ratio of {step_us / (step_us + share):.3f}")


def stack_steps_per_s(urdf: str, display_hz: float, out: Path) -> float:
    """`arm run urdf-hold` of `urdf` in the composed layout (1 s, Ts = 1 ms): the run's steps per second."""
    sets = {"urdf": urdf, "display_hz": display_hz, "duration": 1.0, "layout": "composed"}
    args = [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
    subprocess.run([sys.executable, "-m", "arm_bringup.cli", "run", "urdf-hold", *args, "--no-plots", "--out",
                    str(out)], check=True, capture_output=True)
    return json.loads((out / "report.json").read_text())["steps_per_s"]


def measure_stack(urdf: str, pairs: int) -> None:
    ratios = []
    with tempfile.TemporaryDirectory() as folder:
        for i in range(pairs):                                # interleaved: without, with, without, ...
            without = stack_steps_per_s(urdf, 0.0, Path(folder) / f"without{i}")
            with_view = stack_steps_per_s(urdf, DISPLAY_HZ, Path(folder) / f"with{i}")
            ratios.append(with_view / without)
            print(f"  stack, composed, pair {i + 1}: {without:.0f} steps/s without the view, {with_view:.0f} with "
                  f"it, ratio {ratios[-1]:.3f}")
    print(f"  stack: median ratio with/without {statistics.median(ratios):.3f}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=330)
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--urdf", nargs="+", default=["flex2", "rrr", "panda"])
    ap.add_argument("--stack", type=int, default=0, metavar="PAIRS",
                    help="also PAIRS lockstep runs of urdf-hold without and with the view (rrr's q0 fits rrr only)")
    a = ap.parse_args()
    for urdf in a.urdf:
        measure(urdf, a.steps, a.rounds)
    if a.stack:
        print("rrr through the stack:")
        measure_stack("rrr", a.stack)


if __name__ == "__main__":
    main()
