"""arm_rrr.planning.trajectory: a planned trajectory's arrays are read-only, and the reference hands out samples."""
import numpy as np
import pytest

from arm_rrr.model import RrrParams
from arm_rrr.planning.planner import plan, simulate_local
from arm_rrr.planning.trajectory import PlannedTrajectory

TEXTBOOK = RrrParams()


def test_trajectory_arrays_are_read_only():
    trajectory = simulate_local("local_weighted", 0.0, 0.0, TEXTBOOK, duration=0.1)
    assert isinstance(trajectory, PlannedTrajectory) and trajectory.q.shape == (101, 3)
    with pytest.raises(ValueError):
        trajectory.q[0, 0] = 1.0


def test_reference_hands_out_samples_not_interpolations():
    tr = plan("local_weighted", 0.0, 0.0, [0.0] * 4, duration=0.01)
    assert [tr.index_at(t) for t in (-1.0, 0.0, 0.0049, 0.005, 0.01, 5.0)] == [0, 0, 5, 5, 10, 10]


def test_every_array_is_a_read_only_copy():
    source = {name: np.arange(6.0).reshape(2, 3) + i for i, name in enumerate(("q", "qd", "qdd", "tau"))}
    t = np.array([0.0, 0.5])
    tr = PlannedTrajectory(t=t, **source)
    for name in ("t", "q", "qd", "qdd", "tau"):
        with pytest.raises(ValueError):
            getattr(tr, name)[0] = 1.0
    t[0], source["q"][0, 0] = 9.0, 9.0
    assert tr.t[0] == 0.0 and tr.q[0, 0] == 0.0


def test_the_metrics_of_a_trajectory_are_those_of_its_torques():
    tau = np.array([[3.0, 4.0, 0.0], [0.0, -5.0, 12.0]])
    tr = PlannedTrajectory(t=[0.0, 1.0], q=np.zeros((2, 3)), qd=np.zeros((2, 3)), qdd=np.zeros((2, 3)), tau=tau)
    assert tr.E == 9.0 and tr.tau_max.tolist() == [3.0, 5.0, 12.0]


def test_the_nearest_sample_of_a_grid_that_does_not_start_at_zero():
    zeros = np.zeros((3, 3))
    tr = PlannedTrajectory(t=[1.0, 1.5, 2.0], q=zeros, qd=zeros, qdd=zeros, tau=zeros)
    assert [tr.index_at(t) for t in (0.0, 1.2, 1.3, 1.7, 1.8, 9.0)] == [0, 0, 1, 1, 2, 2]
    one = PlannedTrajectory(t=[0.3], q=zeros[:1], qd=zeros[:1], qdd=zeros[:1], tau=zeros[:1])
    assert one.index_at(5.0) == 0
