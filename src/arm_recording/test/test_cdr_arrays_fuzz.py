"""The per-step CDR readers fuzzed: random, truncated and bit-flipped JointState and JointTrajectory bytes.

A series (arm_recording.cdr_arrays) leaves out exactly the malformed messages when asked to, and raises
ValueError otherwise; the readers it builds on (arm_common.cdr) raise only ValueError.
"""
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from arm_common import cdr
from arm_recording import cdr_arrays
from known_bags import damaged, fuzz_profile

PROFILE = fuzz_profile()
CHEAP = settings(PROFILE, max_examples=PROFILE.max_examples * 5)   # the pure readers: microseconds an example

JOINTS = ("link1", "link2", "motor1", "motor2")
STATE = cdr.encode_joint_state(1_500_000_000, JOINTS, [0.1, 0.2, 0.3, 0.4], [1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0])
TRAJECTORY = cdr.encode_trajectory(2_000_000, JOINTS, [1.0, 2.0, 3.0, 4.0], [0.5, 0.5, 0.5, 0.5])


@CHEAP
@given(st.one_of(damaged(STATE), damaged(TRAJECTORY)))
def test_the_cdr_readers_raise_only_value_error(data):
    for read in (cdr.joint_state_reader(), cdr.trajectory_reader(), cdr.stamp_of):
        try:
            value = read(data)
        except ValueError:
            continue
        if read is cdr.stamp_of:
            assert isinstance(value, int)
            continue
        arrays = [a for a in (getattr(value, f, None) for f in ("position", "velocity", "effort", "positions",
                                                              "velocities", "accelerations")) if a is not None]
        assert all(a.dtype == np.float64 and a.nbytes <= len(data) for a in arrays)   # views inside the bytes


@CHEAP
@given(st.lists(st.one_of(st.just(STATE), damaged(STATE)), min_size=1, max_size=12))
def test_a_series_leaves_out_exactly_the_malformed_messages(raws):
    malformed = []
    stamps, names, arrays = cdr_arrays.series(raws, cdr_arrays.joint_state_layout,
                                              lambda i, reason: malformed.append(i))
    assert len(stamps) == len(raws) - len(malformed) and all(len(a) == len(stamps) for a in arrays)
    intact = [i for i, raw in enumerate(raws) if raw == STATE]
    assert not set(intact) & set(malformed)
    if intact:   # an untouched message reads back as written, whatever surrounds it
        row = [i for i in range(len(raws)) if i not in malformed].index(intact[0])
        assert stamps[row] == 1_500_000_000
        assert np.array_equal(arrays[0][row, [names.index(n) for n in JOINTS]], [0.1, 0.2, 0.3, 0.4])
    try:
        cdr_arrays.series(raws, cdr_arrays.joint_state_layout)
    except ValueError:
        assert malformed        # without a callback, a malformed message is the error
    else:
        assert not malformed
