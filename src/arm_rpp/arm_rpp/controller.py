"""The controllers of the rpp experiment (docs/rpp.md): one per joint, and the three joints together.

The source controls each joint on its own decoupled model, so every joint has its own controller object:

- PIDs on the position error, ``DiscretePid`` (derivative filter, output limit, anti-windup; ``pid_forms``) with
  Table 2's (K, Ti, Td) unchanged in every form, as the source does:
  ``pid_parallel`` = eq 9 as printed, ``pid_interactive`` = eq 10 as printed (series), and for comparison
  ``pid_textbook_parallel`` / ``pid_textbook_series``.
- ``lqr``: u = u_r − k (x − x_r) on the printed state-space model (``arm_rpp.lqr.LqrTracker``), k from a gain set
  (default: the published k), |u| clipped at the effort limit (a state feedback has no state to wind up).

Each controller runs by default on the model it was designed on (``DESIGN_MODEL``; the source's two model sets
disagree, see ``arm_rpp.model``). The PIDs read only the position and run on either model; the LQR needs the
states of the printed models (``check_model``).
"""
from __future__ import annotations

import math

import numpy as np

from arm_common.parameters import ParameterError
from arm_rpp import lqr as rpp_lqr
from arm_rpp.pid_forms import FORMS, TABLE2_GAINS, DiscretePid
from arm_rpp.model import JOINT_NAMES, MODELS, RppParams, RppPlant

PID_FORM_OF = {
    "pid_parallel": "printed_parallel",
    "pid_interactive": "printed_series",
    "pid_textbook_parallel": "textbook_parallel",
    "pid_textbook_series": "textbook_series",
}
CONTROLLERS = (*PID_FORM_OF, "lqr")
DESIGN_MODEL = {**{name: "transfer_function" for name in PID_FORM_OF}, "lqr": "printed_state_space"}


def check_model(controller: str, model: str) -> None:
    """ParameterError unless `controller` can run on the plant model `model`."""
    if controller not in CONTROLLERS:
        raise ParameterError("controller", controller, "one of " + ", ".join(map(repr, CONTROLLERS)))
    if model not in MODELS:
        raise ParameterError("model", model, "one of " + ", ".join(map(repr, MODELS)))
    if controller == "lqr" and model != "printed_state_space":
        raise ParameterError("model", model, "'printed_state_space' for controller 'lqr' (its gains are for the "
                                             "printed models' 4, 2 and 4 states)")


def _clip(u: float, limit: float) -> float:
    return min(max(u, -limit), limit)


class PidJoint:
    """One joint's PID: u_k = DiscretePid(e_k), e_k = r − q_k, q_k = x[0] (the joint position in every model)."""

    def __init__(self, joint: str, controller: str, *, effort_limit: float = math.inf, n: float = 1000.0,
                 anti_windup: str = "conditional"):
        self.form = PID_FORM_OF[controller]
        self.table2 = TABLE2_GAINS[joint]
        self.pid = DiscretePid(FORMS[self.form](*self.table2), n=n, u_min=-effort_limit, u_max=effort_limit,
                               anti_windup=anti_windup)

    def command(self, reference: float, x: np.ndarray, dt: float) -> float:
        return self.pid.update(reference - x[0], dt)

    def design(self) -> dict:
        K, Ti, Td = self.table2
        g, pid = self.pid.gains, self.pid
        return {"form": self.form, "K": K, "Ti": Ti, "Td": Td, "kp": g.kp, "ki": g.ki, "kd": g.kd,
                "derivative_filter_n": pid.n, "filter_time_s": pid.filter_time, "effort_limit": pid.u_max,
                "anti_windup": pid.anti_windup}


class LqrJoint:
    """One joint's LQR tracker u = u_r − k (x − x_r), clipped to ±effort_limit."""

    def __init__(self, joint: str, *, gain_set: str = "published", effort_limit: float = math.inf):
        self.gain_set = gain_set
        self.tracker = rpp_lqr.tracker(joint, gain_set)
        self.published = rpp_lqr.PUBLISHED_GAINS[joint]
        self.effort_limit = effort_limit

    def command(self, reference: float, x: np.ndarray, dt: float) -> float:
        return _clip(self.tracker.command(reference, x), self.effort_limit)

    def design(self) -> dict:
        poles = self.tracker.closed_loop_poles()
        return {"gain_set": self.gain_set, "k": self.tracker.k.tolist(), "published_k": list(self.published),
                "closed_loop_poles": [[float(p.real), float(p.imag)] for p in poles],
                "effort_limit": self.effort_limit}


def joint_controller(joint: str, controller: str, *, lqr_gains: str = "published", effort_limit: float = math.inf,
                     n: float = 1000.0, anti_windup: str = "conditional"):
    """The controller `controller` of `joint` ('joint1'..'joint3'); the PID options are ignored by the LQR."""
    if joint not in JOINT_NAMES:
        raise ValueError(f"joint must be one of {JOINT_NAMES}, got {joint!r}")
    if controller == "lqr":
        return LqrJoint(joint, gain_set=lqr_gains, effort_limit=effort_limit)
    if controller in PID_FORM_OF:
        return PidJoint(joint, controller, effort_limit=effort_limit, n=n, anti_windup=anti_windup)
    raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")


class RppController:
    """The three joints' controllers side by side: the per-step law of the ``rpp_controller`` node.

    currents(r, x, dt) = torques(r, x, dt) / k_t: x is the whole plant state of `model` (``RppPlant`` layout),
    r the three reference positions; each joint's controller sees its own slice of x only.
    """

    def __init__(self, controller: str, model: str | None = None, *, k_t=(1.0, 1.0, 1.0), **options):
        self.controller = controller
        self.model = DESIGN_MODEL.get(controller, "") if model is None else model
        check_model(controller, self.model)
        self.k_t = np.asarray(k_t, dtype=float)
        if self.k_t.shape != (len(JOINT_NAMES),) or not np.all(self.k_t > 0):
            raise ValueError(f"k_t must be {len(JOINT_NAMES)} positive numbers, got {k_t!r}")
        self.plant = RppPlant(RppParams(model=self.model))
        self.joints = tuple(joint_controller(j, controller, **options) for j in JOINT_NAMES)

    def torques(self, reference, x: np.ndarray, dt: float) -> np.ndarray:
        return np.array([c.command(float(reference[j]), x[self.plant.joint_slice(j)], dt)
                         for j, c in enumerate(self.joints)])

    def currents(self, reference, x: np.ndarray, dt: float) -> np.ndarray:
        return self.torques(reference, x, dt) / self.k_t

    def design(self) -> dict:
        return {"controller": self.controller, "model": self.model, "k_t": self.k_t.tolist(),
                "joints": {j: c.design() for j, c in zip(JOINT_NAMES, self.joints)}}


def controller_from_config(c: dict) -> RppController:
    """The controller of an `rpp_controller` configuration (its parameter names)."""
    return RppController(c["controller"], c["model"], k_t=c["k_t"], lqr_gains=c["lqr_gains"],
                         effort_limit=c["effort_limit"], n=c["derivative_filter_n"], anti_windup=c["anti_windup"])
