"""What the report of a run of an arm from a URDF states, computed from a recording (arm_urdf.report writes it).

- The links' and rotors' positions on /joint_states, the reference on /arm/reference (paired by stamp), the
  currents held over each step on /arm/motor_current, the design on /arm/controller_design, the URDF the sim
  ran on /robot_description.
- Over the window (default: the scenario's, else the whole run), per link: the tracking error e = q − q̃ at its
  largest magnitude (signed), its RMS, and its final value; per elastic joint the largest spring twist θ − q;
  per motor: the peak |i|, the RMS of the held current, and the time it spent at its limit in the drive,
  min(current_limit, motor_current_limit_j) (the file's `<arm:motor current_limit>`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from arm_analysis.recording import NotAnalysable, Recording
from arm_analysis.step_metrics import held_rms


@dataclass
class UrdfRun:
    """What the report reads of a recording: the stamps, the published joints' positions, the reference's,
    the held currents (NaN where none was recorded: the last state), and the names."""
    t: np.ndarray
    position: np.ndarray       # (n, joints)
    reference: np.ndarray      # (n, joints), NaN where no reference of that stamp was recorded
    current: np.ndarray        # (n, motors)
    joints: tuple
    motors: tuple
    links: int                 # the first `links` joints are links, the rest rotors
    rec: Recording | None      # None in the rows a long run's plot keeps of each stretch


def from_recording(rec: Recording) -> UrdfRun:
    if not rec.has("/joint_states"):
        raise NotAnalysable(f"{rec.path}: no /joint_states in the recording (did the run start? see its run/logs)")
    states = rec.joint_states
    joints = tuple(states.names)
    motors = tuple(name for name in rec.node("current_driver").get("motors", "").split(",") if name)
    links = len(joints) - sum(name in motors for name in joints)
    reference = np.full((len(states), len(joints)), np.nan)
    if rec.has("/arm/reference"):
        reference = rec.reference.at(states.stamps_ns).columns("position", joints, "/arm/reference")
    current = np.full((len(states), len(motors)), np.nan)
    if rec.has("/arm/motor_current") and motors:
        current = rec.topic("/arm/motor_current").at(states.stamps_ns).columns(
            "effort", motors, "/arm/motor_current")
    return UrdfRun(states.t, states.position, reference, current, joints, motors, links, rec)


def _window(run: UrdfRun, window) -> tuple[tuple, np.ndarray]:
    window = (run.rec.window or (0.0, math.inf)) if window is None else tuple(window)
    window = (max(float(window[0]), float(run.t[0])), min(float(window[1]), float(run.t[-1])))
    mask = (run.t >= window[0] - 1e-9) & (run.t <= window[1] + 1e-9)
    if mask.sum() < 2:
        raise NotAnalysable(f"{run.rec.path}: fewer than two states in the window {list(window)} s")
    return window, mask


def signed_extreme(values: np.ndarray) -> float:
    """The value of largest magnitude, with its sign (NaN for none)."""
    finite = values[np.isfinite(values)]
    return float(finite[np.argmax(np.abs(finite))]) if finite.size else math.nan


def link_errors(run: UrdfRun, mask: np.ndarray) -> dict:
    """Per link: e = q − q̃ at its largest magnitude, its RMS over the samples with a reference, its last value."""
    out = {}
    for j, name in enumerate(run.joints[:run.links]):
        e = (run.position[:, j] - run.reference[:, j])[mask]
        paired = e[np.isfinite(e)]
        out[name] = {"max_abs": float(np.max(np.abs(paired))) if paired.size else math.nan,
                     "signed": signed_extreme(e),
                     "rms": float(np.sqrt(np.mean(paired ** 2))) if paired.size else math.nan,
                     "final": float(paired[-1]) if paired.size else math.nan}
    return out


def motor_limits(driver: dict, motors) -> np.ndarray:
    """Each motor's current limit [A] in the driver's recorded parameters: min(current_limit,
    motor_current_limit_j), inf where neither is given."""
    own = list(driver.get("motor_current_limit", [])) or [math.inf] * len(motors)
    return np.minimum(float(driver.get("current_limit", math.inf)), np.array(own, dtype=float))


def motor_currents(run: UrdfRun, mask: np.ndarray, limits: np.ndarray) -> dict:
    """Per motor: the peak |i|, the RMS of the held current, and the time at its limit (|i| ≥ limit_j) [s]."""
    t, out = run.t[mask], {}
    for k, name in enumerate(run.motors):
        held = run.current[mask, k]
        steps = np.diff(t)
        at_limit = np.isfinite(limits[k]) & (np.abs(held[:-1]) >= limits[k])
        out[name] = {"peak_abs": float(np.nanmax(np.abs(held[:-1]))) if len(held) > 1 else math.nan,
                     "rms": held_rms(t, np.nan_to_num(held)) if len(held) > 1 else math.nan,
                     "at_limit_s": float(np.sum(steps[at_limit]))}
    return out


def spring_twists(run: UrdfRun, mask: np.ndarray, motor_links: dict) -> dict:
    """Per rotor (an elastic motor: a published joint named by its motor): the largest |θ − q| of its spring
    over the window [rad or m]; `motor_links`: motor -> the link it drives (the design record's)."""
    index = {name: j for j, name in enumerate(run.joints)}
    return {rotor: float(np.max(np.abs(run.position[mask, index[rotor]] - run.position[mask, index[link]])))
            for rotor, link in motor_links.items() if rotor in index and link in index}


def analyse(run: UrdfRun, window=None) -> dict:
    """The report of one run (module docstring); non-finite numbers stay NaN (report_writer writes null)."""
    window, mask = _window(run, window)
    limits = motor_limits(run.rec.node("current_driver"), run.motors)
    twists = spring_twists(run, mask, (run.rec.design or {}).get("motor_links", {}))
    return report_of_parts(run, window, link_errors(run, mask), motor_currents(run, mask, limits), twists,
                           int(mask.sum()), len(run.t))


def report_of_parts(run: UrdfRun, window, errors: dict, currents: dict, twists: dict, samples: int,
                    states: int) -> dict:
    """The report from its statistics over the window (of `samples` states of the run's `states`) and what the
    recording says of the run (`run.rec`: of a long run, its last stretch, which holds every status)."""
    rec = run.rec
    design = rec.design or {}
    sim, driver = rec.status("sim"), rec.status("current_driver")
    return {
        "scenario": rec.scenario, "system": rec.system or "urdf", "urdf": rec.node("sim").get("urdf", ""),
        "controller": design.get("law", "unknown"), "settings": rec.settings, "window": list(window),
        "errors": errors, "currents": currents, "spring_twist": twists, "design": design,
        "steps": int(sim.get("steps", states - 1)), "wall_s": float(sim.get("wall_s", "nan")),
        "steps_per_s": float(sim.get("steps_per_s", "nan")),
        "counts": {"rejected": int(driver.get("rejected", 0)), "saturated": int(driver.get("saturated", 0)),
                   "stale": int(sim.get("stale", 0)), "retransmits": int(sim.get("retransmits", 0))},
        "sim_exit_code": int(sim["exit_code"]) if "exit_code" in sim else None,
        "sim_message": rec.status_message("sim"), "truncated": rec.truncated,
        "truncation_reason": rec.truncation_reason, "samples": samples,
    }
