"""What the sim's 3D view costs per lockstep step, against the sim's own work per step, in one process.

    eval "$(./arm env)"; python benchmarks/display_cost.py [--steps 3000]

Times, for flex2-point's defaults: the sim's step (plant step + /joint_states bytes), one shown frame (the
figure, the arm's and the ghost's MarkerArray bytes, the error and current bytes) and, per step, reading the
stamp of a /arm/reference the view receives. Prints µs and the view's share of a step at display_hz = 30:
figures, never pass/fail (the middleware's own cost per step, ~0.7 ms here, is not in either).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from arm_common import cdr, messages, system
from arm_common.motor_law import MotorLaw
from arm_common.parameters import validate
from arm_sim.display_frames import FramePairing, display_every
from arm_sim.marker_cdr import arm_markers, ghost_markers
from arm_sim.parameters import sim_schema
from arm_sim.sim_loop import SimLoop


def per_call_us(fn, n: int) -> float:
    t0 = time.perf_counter()
    for i in range(n):
        fn(i)
    return (time.perf_counter() - t0) / n * 1e6


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3000)
    n = ap.parse_args().steps
    c = validate(sim_schema("flex2"), {"command": "zoh"})
    flex2 = system.get("flex2")
    loop = SimLoop(flex2.make_plant(c), c)
    law = MotorLaw(current=np.zeros(2))    # held at zero: the arm rests where it starts, a steady cost per step
    figure_of = flex2.figure_function(c)
    every = display_every(30.0, c["Ts"])
    x_ref = np.array([1.0, 1.5, 1.0, 1.5])
    reference = cdr.encode_trajectory(0, loop.plant.joint_names, x_ref, np.zeros(4))

    def step(i):
        position, velocity, effort = loop.plant.measure(loop.x, np.zeros(2))
        messages.joint_state(i, loop.plant.joint_names, position, velocity, effort)
        loop.x = loop.plant.step(loop.x, law)

    pairing = FramePairing(loop.plant.joint_names)

    def frame(i):
        position, velocity, _ = loop.plant.measure(loop.x, np.zeros(2))
        arm_markers(figure_of(position), i, 1.6)
        messages.joint_state(i, loop.plant.motor_names, effort=np.zeros(2))
        pairing.state(i, position, velocity)
        x_ref_, e, de = pairing.reference(i, loop.plant.joint_names, x_ref, np.zeros(4))
        ghost_markers(figure_of(x_ref_), i, 1.6)
        messages.joint_state(i, loop.plant.joint_names, e, de)

    step_us = per_call_us(step, n)
    frame_us = per_call_us(frame, max(1, n // 10))
    stamp_us = per_call_us(lambda i: cdr.stamp_of(reference), n)
    view_per_step = frame_us / every + stamp_us
    print(f"sim step (plant step + state bytes): {step_us:8.1f} µs")
    print(f"one shown frame (figure, markers, ghost, error, current): {frame_us:8.1f} µs, every {every} steps")
    print(f"per step: reference stamp read {stamp_us:.1f} µs; the view in all {view_per_step:.1f} µs "
          f"= {100 * view_per_step / step_us:.1f} % of the sim's step")


if __name__ == "__main__":
    main()
