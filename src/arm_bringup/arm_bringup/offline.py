"""The flex2 stack without middleware: the same core objects the nodes use, called in lockstep order.

It is the numpy-only floor of the benchmarks and the oracle of the integration tests: a distributed run
must give bit-identical states, since every node only moves IEEE doubles through CDR.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arm_bringup.stacks import flex2_drive_settings
from arm_common.motor_law import MotorLaw
from arm_control import flex2_gains
from arm_control.gravity_feedforward import feedforward_current
from arm_control.lqr_pid import LqrPid
from arm_control.references import reference
from arm_motor_drive.driver import CurrentDriver, DriverConfig
from arm_motor_drive.electrical import drive_from_config
from arm_sim.flex2_model import Flex2Params, Flex2Plant


@dataclass
class OfflineRun:
    t: np.ndarray
    x: np.ndarray        # (n+1, 8)
    x_ref: np.ndarray    # (n+1, 8)
    current: np.ndarray  # (n, 2) current at each step's start
    diverged_at: float | None


def run_flex2(settings: dict, divergence_limit: float = 1e4) -> OfflineRun:
    s = settings
    params = Flex2Params.from_config(s)
    plant = Flex2Plant(params, s["Ts"], s["substeps"])
    design = flex2_gains.design(params, s["gains"], s["Ts"])
    K = design["K"]
    controller = s["controller"]
    Ki = None
    if controller == "pid_ff":
        Ki = flex2_gains.integral_gain(K, *flex2_gains.operating_linearisation(params))
    law = LqrPid(K, Ki, s["current_limit"])
    driver = CurrentDriver(DriverConfig(n_motors=2, current_limit=s["current_limit"]))
    drive = drive_from_config({**flex2_drive_settings(s), "Ts": s["Ts"]}, 2)
    with_ff = controller in ("pd_ff", "pid_ff")
    ts_ns = int(round(s["Ts"] * 1e9))
    n = int(round(s["duration"] / s["Ts"]))
    x = plant.initial_state()
    xs, refs, currents = [x], [], []
    diverged = None
    for k in range(n):
        t = k * ts_ns * 1e-9
        x_ref, rate = reference(s["reference"], t)
        refs.append(x_ref)
        if s["command"] == "policy":
            fb = law.law(x_ref, rate)
        else:
            fb = MotorLaw(current=law.current(x, x_ref))
        ff = feedforward_current(params, s["feedforward"], x_ref) if with_ff else None
        law.integrate(x, x_ref, s["Ts"])
        cmd = driver.compose(fb, ff, s["Ts"])
        if drive is not None:     # the armature's mean current over the step, motor velocities held
            cmd = MotorLaw(current=drive.run(cmd.current, x[[5, 7]]).i_mean, current_limit=cmd.current_limit)
        currents.append(cmd.current_at(x, 0.0))
        x = plant.step(x, cmd)
        xs.append(x)
        if not np.all(np.isfinite(x)) or np.max(np.abs(x)) > divergence_limit:
            diverged = (k + 1) * s["Ts"]
            break
    refs.append(reference(s["reference"], len(refs) * ts_ns * 1e-9)[0])
    m = len(xs)
    return OfflineRun(np.arange(m) * ts_ns * 1e-9, np.array(xs), np.array(refs[:m]), np.array(currents), diverged)
