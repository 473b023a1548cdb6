"""The stack's loop without middleware (arm_sim.twin.run_lockstep) on a plant whose run is known in closed form:
ẋ = u held over each step of Ts = 0.25 s under u = −2 x, so x_k+1 = (1 − 2 Ts) x_k = x_k / 2, exactly."""
import numpy as np
import pytest

from arm_common.motor_law import MotorLaw
from arm_sim.divergence import DivergenceCheck
from arm_sim.twin import Measurement, TwinRun, run_lockstep

TS = 0.25


class Integrator:
    """One joint, x = (position,); the measurement's effort is 3 × the current of the step that ended there."""
    joint_names, motor_names = ("q",), ("m",)

    def __init__(self, x0=1.0):
        self.x0 = x0

    def initial_state(self):
        return np.array([self.x0])

    def measure(self, x, current):
        return x.copy(), np.zeros(1), 3.0 * current

    def step(self, x, law):
        return x + TS * law.current_at(x, 0.0)


def halving(seen):
    def step_law(m: Measurement) -> MotorLaw:
        seen.append(m)
        return MotorLaw(current=-2.0 * m.position)
    return step_law


def test_each_step_halves_the_state_and_the_run_is_round_duration_over_ts_steps_long():
    run = run_lockstep(Integrator(), halving([]), TS, 1.0)
    assert isinstance(run, TwinRun) and run.diverged_at is None and run.extra == {}
    assert run.x[:, 0].tolist() == [1.0, 0.5, 0.25, 0.125, 0.0625]
    assert run.t.tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert run.current.shape == (4, 1) and run.current[:, 0].tolist() == [-2.0, -1.0, -0.5, -0.25]
    assert len(run_lockstep(Integrator(), halving([]), 0.1, 0.3).t) == 4      # 0.3/0.1 = 2.9999…: 3 steps


def test_the_nodes_see_each_steps_measurement_with_the_current_applied_over_the_step_before():
    seen = []
    run_lockstep(Integrator(), halving(seen), TS, 0.75)
    assert [(m.k, m.t_ns, m.names) for m in seen] == [(0, 0, ("q",)), (1, 250_000_000, ("q",)),
                                                      (2, 500_000_000, ("q",))]
    assert [m.position.tolist() for m in seen] == [[1.0], [0.5], [0.25]]
    assert [m.effort.tolist() for m in seen] == [[0.0], [-6.0], [-3.0]]     # 3 × (none, −2, −1)
    assert all(m.velocity.tolist() == [0.0] for m in seen)


def test_the_applied_current_is_the_laws_at_the_steps_start_within_its_limit():
    run = run_lockstep(Integrator(x0=2.0), lambda m: MotorLaw(current=-2.0 * m.position, current_limit=3.0), TS, 0.5)
    assert run.current[:, 0].tolist() == [-3.0, -2.5]                  # −4 clipped, then −2·1.25 within the limit
    assert run.x[:, 0].tolist() == [2.0, 1.25, 0.625]


def test_a_diverged_state_ends_the_run_at_the_step_that_reached_it():
    growing = lambda m: MotorLaw(current=4.0 * m.position)             # x_k+1 = 2 x_k
    run = run_lockstep(Integrator(), growing, TS, 10.0, DivergenceCheck(limit=10.0))
    assert run.x[:, 0].tolist() == [1.0, 2.0, 4.0, 8.0, 16.0] and run.diverged_at == pytest.approx(1.0)
    assert run.current.shape == (4, 1) and len(run.t) == 5
    unchecked = run_lockstep(Integrator(), growing, TS, 2.0)            # no check: every step runs
    assert unchecked.x[-1, 0] == 256.0 and unchecked.diverged_at is None


def test_the_measurement_is_a_frozen_record():
    m = Measurement(0, 0, ("q",), np.zeros(1), np.zeros(1), np.zeros(1))
    with pytest.raises(AttributeError):
        m.k = 1


def test_a_run_longer_than_the_longest_twin_is_said_to_have_none():
    from arm_sim.twin import LONGEST_TWIN_S, no_twin_note
    assert no_twin_note(LONGEST_TWIN_S) == "" and no_twin_note(20.0) == ""
    assert no_twin_note(3600.0) == ("No twin beside it: the run's 3600 s are longer than the 300 s a twin is run for "
                                    "(it holds every step in memory).")
