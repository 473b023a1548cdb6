"""Which steps the 3D view shows, and each shown state paired with the reference of its stamp
(arm_sim.display_frames); plain numpy, no DDS."""
import numpy as np
import pytest

from arm_sim.display_frames import MAX_PENDING, FramePairing, display_every


def test_display_every():
    assert display_every(30.0, 1e-3) == 33
    assert display_every(30.0, 0.1) == 1          # never less than one step
    assert display_every(0.0, 1e-3) is None


def test_a_frame_every_round_one_over_rate_times_period_steps():
    assert display_every(40.0, 1e-3) == 25 and display_every(60.0, 1e-3) == 17      # 16.67 rounds up
    assert display_every(1e-6, 1e-3) == 1_000_000_000 and display_every(-1.0, 1e-3) is None


def test_frames_pair_state_and_reference_by_stamp_in_either_order():
    p = FramePairing(("a", "b"))
    assert p.state(10, [1.0, 2.0], [0.0, 0.0]) is None                # reference not in yet
    ref, e, de = p.reference(10, ("b", "a"), [5.0, 0.5], [1.0, 0.0])   # matched by name, not by order
    np.testing.assert_allclose(ref, [0.5, 5.0])
    np.testing.assert_allclose(e, [0.5, -3.0])
    np.testing.assert_allclose(de, [0.0, -1.0])
    assert p.reference(20, ("a", "b"), [0.0, 0.0], [0.0, 0.0]) is None    # reference first (sent ahead)
    assert p.state(20, [1.0, 1.0], [0.0, 0.0]) is not None
    assert p.state(20, [1.0, 1.0], [0.0, 0.0]) is None                     # a re-sent state pairs once only
    assert p.reference(30, ("a",), [0.0], [0.0]) is None                   # lacks joint b: never paired
    for k in range(MAX_PENDING * 3):
        p.state(1000 + k, [0.0, 0.0], [0.0, 0.0])                          # no reference ever: bounded
    assert len(p.states) <= MAX_PENDING


def test_the_pair_is_the_reference_and_the_errors_x_minus_reference():
    p = FramePairing(("q1", "q2"))
    p.reference(5, ("q1", "q2", "extra"), [1.0, 2.0, 9.0], [0.5, -0.5, 9.0])   # more joints than the state: fine
    x_ref, e, de = p.state(5, [1.25, 1.5], [1.0, 0.0])
    assert x_ref.tolist() == [1.0, 2.0] and e.tolist() == [0.25, -0.5] and de.tolist() == [0.5, 0.5]
    assert p.states == {} and p.references == {} and p.paired == {5}


def test_a_reference_with_fewer_velocities_than_joints_pairs_with_nothing():
    p = FramePairing(("q1",))
    assert p.reference(5, ("q1", "q2"), [1.0, 2.0], [0.5]) is None and p.references == {}
    assert p.state(5, [1.0], [0.0]) is None


def test_a_paired_stamp_is_not_paired_again_by_a_late_reference():
    p = FramePairing(("q",))
    p.state(7, [1.0], [0.0])
    assert p.reference(7, ("q",), [0.0], [0.0]) is not None
    assert p.reference(7, ("q",), [0.0], [0.0]) is None                     # a copy of the reference
    assert p.state(7, [1.0], [0.0]) is None


def test_at_most_max_pending_frames_wait_and_the_oldest_is_dropped_first():
    assert MAX_PENDING == 64
    p = FramePairing(("q",))
    for k in range(MAX_PENDING + 1):
        p.reference(k, ("q",), [float(k)], [0.0])                            # references sent ahead, no state
    assert sorted(p.references) == list(range(1, MAX_PENDING + 1))
    assert p.state(0, [0.0], [0.0]) is None                                 # its reference was dropped
    assert p.state(MAX_PENDING, [1.0], [0.0])[0].tolist() == [float(MAX_PENDING)]
    for k in range(MAX_PENDING):
        p.state(100 + k, [0.0], [0.0])
    assert len(p.states) == MAX_PENDING and min(p.states) == 100 + 0 and 0 not in p.states


@pytest.mark.parametrize("late", [0, 1])
def test_the_values_are_copied_as_floats(late):
    p = FramePairing(("q",))
    positions = [3]
    calls = [lambda: p.state(1, positions, [0]), lambda: p.reference(1, ("q",), [1], [2])]
    assert calls[late]() is None
    x_ref, e, de = calls[1 - late]()
    assert x_ref.dtype == float and e.tolist() == [2.0] and de.tolist() == [-2.0]
