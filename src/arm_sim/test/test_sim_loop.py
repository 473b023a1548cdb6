"""The simulator's steps (arm_sim.sim_loop): which command a step takes and how a step ends; without ROS."""
import numpy as np
import pytest

from arm_common import cdr, messages, motor_command
from arm_common.errors import EXIT_DIVERGED
from arm_common.motor_law import MotorLaw
from arm_sim.sim_loop import SimLoop, UnsupportedCommand
from arm_sim.supervisor import EXIT_NO_ANSWER

MS = 1_000_000
read = cdr.joint_state_reader()


class Integrator:
    """One joint driven by one motor: x = (θ, ω), ω integrates the current over the step (Ts = 1 ms)."""
    joint_names, motor_names = ("j",), ("m",)
    supports_policy = True

    def initial_state(self):
        return np.zeros(2)

    def measure(self, x, current):
        return x[0::2], x[1::2], 2.0 * np.asarray(current)       # effort: a torque constant of 2

    def step(self, x, law):
        u = law.current_at(x, 0.0)
        return np.array([x[0] + 1e-3 * x[1], x[1] + 1e-3 * u[0]])

    def statistics(self):
        return {"substeps": 7}


def loop(command="zoh", duration=0.003, limit=1e4, log=None, plant=None):
    c = {"command": command, "system": "test", "Ts": 1e-3, "duration": duration, "divergence_limit": limit}
    return SimLoop(plant or Integrator(), c, log or (lambda text: None))


def command(t_ns, current, names=("m",)):
    return read(messages.joint_state(t_ns, names, effort=current))


def test_a_lockstep_command_counts_only_for_the_current_step_of_a_running_loop():
    s = loop()
    assert s.accepts(0) and not s.accepts(1 * MS) and not s.accepts(0, running=False)
    assert s.counts["stale"] == 2


def test_a_zoh_command_is_its_currents_and_a_policy_command_its_labelled_law():
    assert np.array_equal(loop().read(command(0, [1.5])).current, [1.5])
    law = MotorLaw(current=np.array([0.5]), gain=np.array([[2.0, 1.0]]), reference=np.array([1.0, 0.0]),
                   reference_rate=np.array([0.0, 0.0]), current_limit=4.0)
    got = loop("policy").read(read(motor_command.command_message(0, True, ("j",), ("m",), law)))
    assert np.array_equal(got.gain, law.gain) and np.array_equal(got.reference, law.reference)
    assert got.current_limit == 4.0


def test_a_malformed_command_is_logged_and_counted_stale_a_non_finite_one_rejected():
    logged = []
    s = loop(log=logged.append)
    assert s.read(command(0, [1.0], names=("other",))) is None
    assert s.counts["stale"] == 1 and logged == ["malformed command ignored: missing 'm'"]
    assert s.read(command(0, [float("nan")])) is None and s.read(command(0, [float("inf")])) is None
    assert s.counts["rejected_non_finite"] == 2 and s.counts["stale"] == 1


def test_a_step_integrates_the_law_and_the_next_state_carries_the_applied_current():
    s = loop()
    applied = s.step(MotorLaw(current=np.array([3.0]), current_limit=2.0))
    assert np.array_equal(applied, [2.0]) and s.k == 1 and s.t_ns == 1 * MS
    assert np.array_equal(s.x, [0.0, 2e-3])
    state = read(s.state_message(applied))
    assert state.stamp_ns == 1 * MS and np.array_equal(state.effort, [4.0])
    assert np.array_equal(read(s.state_message()).effort, [0.0])      # a re-sent state: no current given


def test_a_diverged_state_ends_the_run_with_exit_3():
    s = loop(limit=1.0)
    s.step(MotorLaw(current=np.array([500.0])))
    assert s.diverged() is None                                       # |ω| = 0.5
    s.step(MotorLaw(current=np.array([1500.0])))
    assert s.diverged() == (EXIT_DIVERGED, "diverged at t=0.002000 s (|x| > 1 or not finite)")


def test_after_a_step_the_watchdog_flag_or_the_last_lockstep_step_ends_the_run():
    s = loop(duration=0.002)
    s.step(MotorLaw(current=np.zeros(1)))
    assert s.after_step([]) is None
    assert s.after_step(["lqr_pid"]) == (EXIT_NO_ANSWER, "lqr_pid stopped answering: the driver's watchdog sent "
                                                         "the safe command for t=0.000000 s; run ended")
    s.step(MotorLaw(current=np.zeros(1)))
    assert s.over and s.after_step([]) == (0, "run complete")
    assert s.after_step([], lockstep=False) is None                   # real time: the supervisor closes it


def test_the_final_values_keep_their_order_and_add_the_plants_statistics():
    s = loop()
    s.accepts(5)
    values = s.final_values(0, 2.0, {"malformed /arm/motor_current": 1}, {"rt_held": 0})
    assert list(values) == ["steps", "final_stamp_ns", "wall_s", "steps_per_s", "exit_code", "stale",
                            "retransmits", "malformed /arm/motor_current", "rt_held", "substeps"]
    assert values["stale"] == 1 and values["substeps"] == 7


def test_policy_needs_a_plant_that_integrates_a_law():
    class HeldOnly(Integrator):
        supports_policy = False
    with pytest.raises(UnsupportedCommand) as err:
        loop("policy", plant=HeldOnly())
    assert str(err.value) == "parameter 'command' = 'policy' is invalid for system 'test': allowed 'zoh'"


def test_a_new_loop_starts_at_step_0_with_nothing_counted():
    s = loop()
    assert (s.k, s.t_ns, s.n_steps, s.ts_ns, s.over) == (0, 0, 3, MS, False)
    assert s.counts == {"stale": 0, "retransmits": 0} and s.x.tolist() == [0.0, 0.0]


def test_every_stale_or_malformed_command_counts_once():
    logged = []
    s = loop(log=logged.append)
    s.accepts(5)
    assert s.read(command(0, [1.0], names=("other",))) is None
    assert s.read(read(messages.joint_state(0, ("m",), effort=[]))) is None          # an array too short
    assert s.counts["stale"] == 3 and len(logged) == 2 and logged[1].startswith("malformed command ignored: missing")


def test_the_applied_current_is_the_laws_at_the_start_of_the_step():
    """A policy law's reference ramps over the step: the current the next state carries is that of τ = 0."""
    s = loop("policy")
    law = MotorLaw(current=np.array([0.5]), gain=np.array([[2.0, 0.0]]), reference=np.array([1.0, 0.0]),
                   reference_rate=np.array([10.0, 0.0]))
    assert s.step(law).tolist() == [2.5]                                              # 0.5 + 2 (1 − 0)


def test_the_watchdogs_flag_names_the_time_of_the_step_it_was_sent_for():
    s = loop(duration=0.01)
    s.step(MotorLaw(current=np.zeros(1)))
    s.step(MotorLaw(current=np.zeros(1)))
    assert s.after_step(["lqr_pid", "feedforward"])[1] == (
        "lqr_pid, feedforward stopped answering: the driver's watchdog sent the safe command for t=0.001000 s; "
        "run ended")


def test_a_plant_without_statistics_adds_none_to_the_final_values():
    class Plain:
        joint_names, motor_names, supports_policy = ("j",), ("m",), False
        initial_state, measure, step = Integrator.initial_state, Integrator.measure, Integrator.step
    s = loop(plant=Plain())
    values = s.final_values(4, 0.0, {}, {})
    assert values == {"steps": 0, "final_stamp_ns": 0, "wall_s": "0.000", "steps_per_s": "0", "exit_code": 4,
                      "stale": 0, "retransmits": 0}
