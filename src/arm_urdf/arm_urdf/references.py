"""An arm's reference from a URDF, as the full state x̃ the laws expect (the links' positions and velocities,
each rotor at its link plus the spring twist that holds gravity there: `protocol.reference_state`) and its rate.

- ``hold``: the set point from t = 0;
- ``point``: a quintic from q0 to the set point (`arm_control.trajectories.Quintic`), from `move_start` over
  `move_time`;
- ``trajectory``: the rows of a file (`arm_control.trajectories.load_trajectory`).

The rate is (q̇, q̈) on the links and the link's (q̇, q̈) on each rotor: the change of the gravity twist with the
pose is left out of the rotors' rate (the laws read the rate only for the links' accelerations).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from arm_control.model_based.protocol import reference_state
from arm_control.model_based.weights import published_link
from arm_common.parameters import ParameterError
from arm_control.trajectories import Quintic, load_trajectory
from arm_urdf.errors import UrdfError


def poses(model, cfg: dict) -> tuple[np.ndarray, np.ndarray]:
    """(q0, set point) of a node's parameters: [] means all zero for q0, and q0 for the set point (a trajectory's
    last row when the reference is a file)."""
    n = model.link_count
    q0 = np.asarray(cfg["q0"], dtype=float) if len(cfg["q0"]) else np.zeros(n)
    if len(cfg["set_point"]):
        goal = np.asarray(cfg["set_point"], dtype=float)
    elif cfg.get("trajectory"):
        goal = trajectory_of(cfg["trajectory"], model.joint_names[:n]).positions[-1].copy()
    else:
        goal = q0.copy()
    for name, q in (("q0", q0), ("set_point", goal)):
        if q.size != n:
            raise ParameterError(name, q.tolist(), f"{n} link positions ({', '.join(model.joint_names[:n])}) or []")
        try:
            model.within_limits(q, name)
        except UrdfError as err:
            raise ParameterError(name, q.tolist(), f"positions within the joints' limits ({err.field}: "
                                 f"{str(err).split(': ', 2)[-1]})") from None
    return q0, goal


@lru_cache(maxsize=4)
def trajectory_of(path: str, joints: tuple):
    """The trajectory file a `trajectory` setting names (a path, or package://PACKAGE/PATH)."""
    from arm_urdf.builtin import file_of
    return load_trajectory(file_of(path), joints)


# What of a node's parameters shapes its reference: a reference is prepared once for each set of these values.
SHAPING = ("reference", "q0", "set_point", "move_start", "move_time", "trajectory")


class _Held:
    """The set point from t = 0, at rest."""

    def __init__(self, goal: np.ndarray):
        self.goal = goal

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        zero = np.zeros_like(self.goal)
        return self.goal.copy(), zero, zero


class Prepared:
    """The reference of one model and one set of shaping parameters: the poses checked and the motion built
    once, not at every step (the reference node asks for one each step)."""

    def __init__(self, model, cfg: dict):
        self.model = model
        q0, goal = poses(model, cfg)
        kind = cfg["reference"]
        if kind == "hold":
            self.motion = _Held(goal)
        elif kind == "point":
            self.motion = Quintic(q0, goal, cfg["move_start"], cfg["move_time"])
        elif kind == "trajectory":
            self.motion = trajectory_of(cfg["trajectory"], model.joint_names[:model.link_count])
        else:
            raise ValueError(f"parameter 'reference' = {kind!r} is invalid: allowed hold, point, trajectory")
        self._owner = published_link(model)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(x̃(t), dx̃/dt(t)) on the interleaved state (module docstring)."""
        q, v, a = self.motion.sample(t)
        x_ref = reference_state(self.model, q, v)
        rate = np.zeros_like(x_ref)
        rate[0::2] = x_ref[1::2]
        rate[1::2] = np.asarray(a, dtype=float)[self._owner]
        return x_ref, rate


def prepared(model, cfg: dict) -> Prepared:
    """The `Prepared` reference of these parameters (built at the first call with their values)."""
    key = tuple((name, _hashable(cfg.get(name))) for name in SHAPING)
    return _prepared(model, key)


def _hashable(value):
    return tuple(value) if isinstance(value, (list, tuple, np.ndarray)) else value


@lru_cache(maxsize=8)
def _prepared(model, key: tuple) -> Prepared:
    return Prepared(model, {name: value for name, value in key if value is not None})


def link_motion(model, cfg: dict, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, q̇, q̈) of the links at time t [s]."""
    return prepared(model, cfg).motion.sample(t)


def reference(model, cfg: dict, t: float) -> tuple[np.ndarray, np.ndarray]:
    """(x̃(t), dx̃/dt(t)) on the interleaved state (module docstring)."""
    return prepared(model, cfg).at(t)
