"""Readings of flex2's integral action (pid_ff) tried against the published tables.

The dissertation gives the integral action in one sentence (chapter 3: "K_i para u1 (K_i1, K_i3, K_i5, K_i7) ... e
para u2 (...)"), a block diagram whose integral reads "K_i ∫ e dt", and the errors e_i = x̃_i − x_i. Everything
else is a reading. Each `Reading` here changes one thing against the one the stack runs (`AS_RUN`):

    u = K e + K_i' z,   ż = S (x̃ − x)_{1,3,5,7} + offset,   K_i' = −K_i (the sign that is stable)

- control-law readings (`kind="law"`): the sign of each integrated error, K_i's rows, columns and units, the
  integrator's start, a limit on the integral current, the reference it integrates against, and how the sampled
  integral is formed (`update`): left sum (as run), right sum, trapezoid, or `exact` (z integrated with the plant
  inside each policy step). They only change pid_ff.
- measurement readings (`kind="statistic"`): how the table's number is taken from the window [15, 20] s. They
  change every controller, so pd and pd_ff tell whether they can hold.

`run_reading` runs a reading through the same lockstep loop as the twin (the as-run reading equals
`arm_common.system.simulate` bit for bit), `rest_errors` gives the point case's rest state from the model alone.
Why no control-law reading can move e5 at fixed e1: at rest the link rows of the model say k_s(θM − θ) = G(θ)
whatever the motor currents are (docs/flex2-model.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import fsolve

from arm_flex2.analysis import ERROR_SIGN
from arm_common.motor_law import MotorLaw
from arm_common.system import get as get_system
from arm_control.lqr_pid import LqrPid
from arm_flex2 import gains
from arm_flex2.feedforward import feedforward_current
from arm_flex2.control import law_from_config
from arm_flex2.references import reference
from arm_flex2 import model as fm
from arm_motor_drive.step import DriverStep
from arm_sim.divergence import DivergenceCheck
from arm_flex2.plant import plant_from_config
from arm_sim.stiff_step import ExponentialStepper
from arm_sim.twin import run_lockstep

POSITIONS = list(gains.INTEGRATED_STATES)      # e1, e3, e5, e7 in the state order
WINDOW = (15.0, 20.0)


@dataclass(frozen=True)
class Reading:
    name: str
    what: str                                   # the reading, in one line
    basis: str                                  # what in the text allows it
    kind: str = "law"                           # law | statistic
    signs: tuple = (1.0, 1.0, 1.0, 1.0)         # S: the sign each integrated error gets
    ki: str = "as_run"                          # a key of integral_matrix's table
    start: float = 0.0                          # s: the integral starts here (z = 0 before)
    preload: bool = False                       # z(0) such that K_i' z(0) is the as-run rest integral current
    limit: float = math.inf                     # A: |K_i' z| per motor, with conditional integration
    spring_offset: bool = False                 # integrate the motor errors against x̃ + G(x̃)/k_s
    update: str = "left"                        # left (as run) | right | trapezoid | exact
    statistic: str = "max_abs"                  # see STATISTICS


def integral_matrix(reading: Reading, K: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """K_i' of a reading (2×4, acting on z): the stack's oriented K_i, changed as the reading says."""
    stable = gains.integral_gain(K, A, B)                 # −K_i for the published variant
    matrix = {"as_run": stable, "printed_sign": -stable, "rows_swapped": stable[::-1],
              "state_order": stable[:, [0, 2, 1, 3]],    # columns read as (θ1, θM1, θ2, θM2)
              "per_degree": stable * (math.pi / 180),    # K_i per degree of error, errors in rad
              "degrees": stable * (180 / math.pi)}[reading.ki]   # errors integrated in degrees
    return matrix * np.asarray(reading.signs)


# The statistic of Tables 3–7 over the window, per error column (e: rows = samples in the window).
def _at_largest_norm(e):
    return e[np.argmax(np.linalg.norm(e[:, POSITIONS], axis=1))]


STATISTICS = {
    "max_abs": lambda e: e[np.argmax(np.abs(e), axis=0), range(e.shape[1])],   # as run: value at max |e_i|
    "max": lambda e: e.max(axis=0),                                              # the largest signed value
    "min": lambda e: e.min(axis=0),
    "mean": lambda e: e.mean(axis=0),
    "final": lambda e: e[-1],                                                    # the value at t = 20 s
    "at_largest_norm": _at_largest_norm,     # every e_i at the instant of the largest |(e1, e3, e5, e7)|
}


def window_statistic(t: np.ndarray, e: np.ndarray, statistic: str, window=WINDOW) -> dict:
    """{e1..e8: value} of a statistic over the window (max_abs equals `windowed_extremes`)."""
    mask = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    values = STATISTICS[statistic](e[mask])
    return {f"e{i + 1}": float(v) for i, v in enumerate(values)}


class ReadingLaw:
    """The pid_ff feedback of a reading over one control step: its integral state and what enters the law."""

    def __init__(self, reading: Reading, K: np.ndarray, Ki: np.ndarray, params: fm.Flex2Params, Ts: float,
                 preload: np.ndarray | None = None):
        self.reading, self.K, self.Ki, self.params, self.Ts = reading, K, Ki, params, Ts
        self.z = np.zeros(4) if preload is None else np.linalg.lstsq(Ki, preload, rcond=None)[0]
        self._previous = None                               # trapezoid: the last step's integrand

    def integrand(self, x: np.ndarray, x_ref: np.ndarray) -> np.ndarray:
        s = np.asarray(x_ref, dtype=float)[POSITIONS] - np.asarray(x, dtype=float)[POSITIONS]
        if self.reading.spring_offset:
            G = fm.gravity(self.params, x_ref[0], x_ref[2])
            s = s + np.array([0.0, 0.0, G[0], G[1]]) / self.params.k_s
        return s

    def integral_current(self) -> np.ndarray:
        return np.clip(self.Ki @ self.z, -self.reading.limit, self.reading.limit)

    def _advance(self, dz: np.ndarray) -> None:
        if math.isfinite(self.reading.limit):
            pushing = np.abs(self.Ki @ self.z) >= self.reading.limit
            if np.any(pushing & (np.sign(self.Ki @ dz) == np.sign(self.Ki @ self.z))):
                return                                      # conditional integration: no wind-up
        self.z = self.z + dz

    def step(self, t: float, x: np.ndarray, x_ref: np.ndarray, rate: np.ndarray) -> MotorLaw:
        """The feedback law of the step at t (sampled readings): PD gain and reference, held integral current."""
        s = self.integrand(x, x_ref) * (t >= self.reading.start - 1e-12)
        update = self.reading.update
        if update == "right":
            self._advance(s * self.Ts)
        elif update == "trapezoid":
            if self._previous is not None:
                self._advance((self._previous + s) * (self.Ts / 2))
            self._previous = s
        law = MotorLaw(current=self.integral_current(), gain=self.K, reference=np.asarray(x_ref, dtype=float),
                       reference_rate=np.asarray(rate, dtype=float))
        if update == "left":
            self._advance(s * self.Ts)
        return law


class ExactIntegralPlant:
    """flex2 with the integral inside each policy step (reading update="exact"): y = (x, z, t) integrated
    together by the same exponential stepper, u = K e + K_i' z evaluated continuously by the law's gain."""

    joint_names = fm.JOINT_NAMES
    motor_names = fm.MOTOR_NAMES

    def __init__(self, params: fm.Flex2Params, kind: str, Ts: float, substeps: int):
        self.params, self.kind = params, kind
        B = np.zeros((13, 2))
        B[:8] = fm.input_matrix(params)
        self.stepper = ExponentialStepper(self._f, self._jacobian, B, Ts, substeps)

    def _f(self, y, U):
        x_ref, _ = reference(self.kind, y[12])
        return np.concatenate([fm.derivative(self.params, y[:8], U), x_ref[POSITIONS] - y[POSITIONS], [1.0]])

    def _jacobian(self, y):
        J = np.zeros((13, 13))
        J[:8, :8] = fm.jacobian(self.params, y[:8])
        J[range(8, 12), POSITIONS] = -1.0
        J[8:12, 12] = reference(self.kind, y[12])[1][POSITIONS]
        return J

    def initial_state(self):
        return np.zeros(13)

    def measure(self, y, current):
        return y[0:8:2], y[1:8:2], np.asarray(current, dtype=float)

    def step(self, y, law):
        return self.stepper.step(y, law)


def _augmented_law(law: MotorLaw, Ki: np.ndarray) -> MotorLaw:
    """The step's law on y = (x, z, t): gain [K, −K_i', 0] so that gain·(ỹ − y) = K e + K_i' z."""
    gain = np.hstack([law.gain, -Ki, np.zeros((2, 1))])
    return MotorLaw(current=law.current, gain=gain, reference=np.concatenate([law.reference, np.zeros(5)]),
                    reference_rate=np.concatenate([law.reference_rate, np.zeros(5)]),
                    current_limit=law.current_limit)


@dataclass
class ReadingRun:
    t: np.ndarray
    x: np.ndarray
    x_ref: np.ndarray
    diverged_at: float | None
    extra: dict = field(default_factory=dict)

    @property
    def errors(self) -> np.ndarray:
        return ERROR_SIGN * (self.x - self.x_ref)

    def table(self, statistic: str = "max_abs") -> dict:
        return window_statistic(self.t, self.errors, statistic)


class ErrorBound:
    """The sim's divergence check, plus: a position error above `bound` rad after `after` s ends the run (an
    unstable reading whose angles only wind round, far below the sim's limit)."""

    def __init__(self, check: DivergenceCheck, kind: str, Ts: float, bound: float, after: float = 5.0):
        self.check, self.kind, self.Ts, self.bound, self.after = check, kind, Ts, bound, after
        self.steps = 0

    def diverged(self, x) -> bool:
        self.steps += 1
        t = self.steps * self.Ts
        if t > self.after and np.abs(x[POSITIONS] - reference(self.kind, t)[0][POSITIONS]).max() > self.bound:
            return True
        return self.check.diverged(x)


def reading_feedback(reading: Reading, ctl: dict) -> tuple[LqrPid, ReadingLaw | None, np.ndarray | None]:
    """(the PD law, the reading's integral law, K_i') of an lqr_pid configuration; the last two None without
    integral action."""
    params = fm.Flex2Params.from_config(ctl)
    pd, _ = law_from_config({**ctl, "integral": False})
    if not ctl["integral"]:
        return pd, None, None
    A, B = gains.operating_linearisation(params)
    Ki = integral_matrix(reading, pd.K, A, B)
    preload = rest_integral_current(params) if reading.preload else None
    return pd, ReadingLaw(reading, pd.K, Ki, params, ctl["Ts"], preload), Ki


def _feedforward(ff: dict | None):
    """x̃ → the feedforward node's current (None without one)."""
    if ff is None:
        return lambda x_ref: None
    params = fm.Flex2Params.from_config(ff)
    return lambda x_ref: feedforward_current(params, ff["feedforward"], x_ref)


def _feedback(pd: LqrPid, law: ReadingLaw | None, exact: bool, t: float, x, x_ref, rate) -> MotorLaw:
    """The feedback law of a step: PD alone, PD whose integral the plant carries (exact), or the reading's."""
    if law is None:
        return pd.law(x_ref, rate)
    if exact:
        return MotorLaw(current=np.zeros(2), gain=pd.K, reference=x_ref, reference_rate=rate)
    return law.step(t, x, x_ref, rate)


def run_reading(reading: Reading, settings: dict, error_bound: float | None = None) -> ReadingRun:
    """A flex2 run (the scenario's settings, policy mode) with the integral action of `reading`.

    The same loop as the twin (`arm_flex2.system`: reference, feedback, feedforward, driver, plant);
    only the feedback node's integral is the reading's. Controllers without integral action run unchanged.
    `error_bound` (rad): stop the run as diverged when a position error exceeds it after 5 s (`ErrorBound`)."""
    cfg = {n.name: n.params for n in get_system("flex2").resolve(settings)}
    kind, ctl, sim = cfg["reference"]["reference"], cfg["lqr_pid"], cfg["sim"]
    if ctl["command"] != "policy":
        raise ValueError("the readings are of the policy-mode reproduction (command=policy)")
    pd, law, Ki = reading_feedback(reading, ctl)
    exact = law is not None and reading.update == "exact"
    if exact and (reading.start or reading.preload or math.isfinite(reading.limit) or reading.spring_offset):
        raise ValueError(f"reading {reading.name!r}: update='exact' integrates the plain integral only")
    Ts = sim["Ts"]
    plant = ExactIntegralPlant(fm.Flex2Params.from_config(sim), kind, Ts, sim["substeps"]) if exact \
        else plant_from_config(sim)
    feedforward, driver = _feedforward(cfg.get("feedforward")), DriverStep.from_config(cfg["current_driver"])
    references = []

    def step_law(m):
        x = np.empty(8)
        x[0::2], x[1::2] = m.position, m.velocity
        t = m.t_ns * 1e-9
        x_ref, rate = reference(kind, t)
        references.append(x_ref)
        fb = _feedback(pd, law, exact, t, x, x_ref, rate)
        composed = driver.compose(fb, feedforward(x_ref), x[[5, 7]])[0]
        return _augmented_law(composed, Ki) if exact else composed

    check = DivergenceCheck(sim["divergence_limit"])
    if error_bound is not None:
        check = ErrorBound(check, kind, Ts, error_bound)
    run = run_lockstep(plant, step_law, Ts, sim["duration"], check)
    references.append(reference(kind, len(references) * int(round(Ts * 1e9)) * 1e-9)[0])
    extra = {"z": run.x[:, 8:12]} if exact else {}
    return ReadingRun(run.t, run.x[:, :8], np.array(references[:len(run.t)]), run.diverged_at, extra)


# --- the point case at rest, from the model alone -------------------------------------------------------------

def _rest(params: fm.Flex2Params, constraint, guess) -> np.ndarray:
    """Positions (x1, x3, x5, x7) and currents U where the model is at rest (zero velocities) and the two
    controller equations `constraint(x, U)` hold: the link rows of `fm.derivative` give the balance."""
    def equations(v):
        x = np.zeros(8)
        x[POSITIONS] = v[:4]
        a = fm.derivative(params, x, v[4:])[[1, 3, 5, 7]]
        return np.concatenate([a / np.array([1.0, 1.0, 1e6, 1e6]), constraint(x, v[4:])])
    return fsolve(equations, guess, xtol=1e-13)


def rest_errors(params: fm.Flex2Params, Ki: np.ndarray | None = None, integral_current=None,
                spring_offset: bool = False, feedforward: str = "published") -> dict:
    """The point case's rest errors e = x − x̃ (e1, e3, e5, e7).

    With `Ki` (integral active, not limited): ż = 0 requires K_i'·(x̃ − x) = 0, which with the balance fixes the
    state whatever K and the feedforward are. Otherwise the PD (+ feedforward) + a fixed `integral_current`."""
    x_ref, _ = reference("point", 0.0)
    K = gains.orient_gain(gains.PUBLISHED_K, *gains.operating_linearisation(params))
    offset = np.zeros(4)
    if spring_offset:
        offset[2:] = fm.gravity(params, x_ref[0], x_ref[2]) / params.k_s
    if Ki is not None:
        def constraint(x, U):
            return Ki @ (x_ref[POSITIONS] - x[POSITIONS] + offset) / 1e4
    else:
        ff = feedforward_current(params, feedforward, x_ref)
        held = np.zeros(2) if integral_current is None else np.asarray(integral_current)

        def constraint(x, U):
            return (K @ (x_ref - x) + ff + held - U) / 1e3
    guess = np.concatenate([x_ref[POSITIONS] + [0.02, 0.0, -0.02, -0.005], [1179.0, 1769.0]])
    v = _rest(params, constraint, guess)
    e = v[:4] - x_ref[POSITIONS]
    return {"e1": e[0], "e3": e[1], "e5": e[2], "e7": e[3], "U": v[4:]}


def rest_integral_current(params: fm.Flex2Params) -> np.ndarray:
    """K_i'·z at the as-run rest state: the PD's shortfall the integral carries there (point case)."""
    x_ref, _ = reference("point", 0.0)
    A, B = gains.operating_linearisation(params)
    K = gains.orient_gain(gains.PUBLISHED_K, A, B)
    r = rest_errors(params, gains.integral_gain(K, A, B))
    x = x_ref.copy()
    x[POSITIONS] += [r["e1"], r["e3"], r["e5"], r["e7"]]
    return r["U"] - K @ (x_ref - x) - feedforward_current(params, "published", x_ref)


# --- the readings tried ---------------------------------------------------------------------------------------

_FIGURE = "the block diagram (Figura 14): 'e → K_i ∫ dt' with no sign or limit"
_GAINS = "chapter 3: 'para u1 (K_i1, K_i3, K_i5, K_i7) ... para u2 (...)', no units"
AS_RUN = Reading("as_run", "u = K e − K_i ∫(x̃ − x), z(0) = 0, left sum, held over the step",
                 "the printed K_i on the tables' error x − x̃ (the sign the tables need); the only stable sign")
READINGS = (
    AS_RUN,
    Reading("printed_sign", "u = K e + K_i ∫(x̃ − x)", "the printed K_i on the printed e = x̃ − x",
            ki="printed_sign"),
    *(Reading(f"flip_{n}", f"{n} integrated with the other sign", _FIGURE, signs=tuple(-1.0 if j == i else 1.0
                                                                                      for j in range(4)))
      for i, n in enumerate(("e1", "e3", "e5", "e7"))),
    Reading("rows_swapped", "K_i's u1 row drives u2 and the u2 row u1", _GAINS, ki="rows_swapped"),
    Reading("state_order", "K_i's columns in the order (θ1, θM1, θ2, θM2)", _GAINS, ki="state_order"),
    Reading("per_degree", "K_i per degree of error (× π/180)", _GAINS, ki="per_degree"),
    Reading("degrees", "errors integrated in degrees (× 180/π)", _GAINS, ki="degrees"),
    Reading("preloaded", "z(0) set so that K_i'z(0) is the rest integral current (no integral transient)",
            "the integral's limits are illegible in the figure ('∫_a')", preload=True),
    Reading("from_window", "the integral starts at t = 15 s (z = 0 before)", "the same illegible lower limit",
            start=15.0),
    Reading("limited_1000", "|K_i' z| ≤ 1000 A per motor, conditional integration", "anti-windup (none printed)",
            limit=1000.0),
    Reading("spring_offset", "motor errors integrated against x̃ + G(x̃)/k_s (the motor angle that holds x̃)",
            "'x̃ the desired states ... of the links and of the motor shaft'", spring_offset=True),
    Reading("right_sum", "z_{k+1} = z_k + Ts e_k used in step k (right sum)", "sampled integral", update="right"),
    Reading("trapezoid", "z_k = z_{k−1} + Ts (e_{k−1} + e_k)/2", "sampled integral", update="trapezoid"),
    Reading("exact", "z integrated with the plant inside each step (continuous PID)",
            "the dissertation's continuous-time simulation", update="exact"),
    *(Reading(f"stat_{s}", f"table value: {s} over [15, 20] s", "'o valor do maior erro para t = [15:20]'",
              kind="statistic", statistic=s) for s in ("max", "min", "mean", "final", "at_largest_norm")),
)
BY_NAME = {r.name: r for r in READINGS}
