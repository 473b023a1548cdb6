"""A recording read stretch by stretch (arm_analysis.recording_chunks) against the whole of it read at once
(arm_analysis.load, the oracle): the stretches' steps are the whole's, each in its own stretch; a late copy of
a step handed on already is left out and counted; a recording of one stretch is the whole, array for array."""
import numpy as np
import pytest

pytest.importorskip("mcap")

from arm_analysis import load, recording_chunks  # noqa: E402
from arm_analysis.recording_chunks import Chunked, chunks, first_stretch  # noqa: E402
from known_bags import write_bag, write_long_flex2_bag  # noqa: E402


@pytest.fixture(scope="module")
def long_bag(tmp_path_factory):
    return write_long_flex2_bag(tmp_path_factory.mktemp("long") / "run")


def test_the_stretches_hold_the_whole_runs_steps_each_in_its_own(long_bag):
    path, x, _, _ = long_bag
    whole = load(path)
    parts = list(chunks(path, 60.0))
    assert len(parts) == 3
    for k, part in enumerate(parts):
        t = part.joint_states.t
        assert np.all((t >= 60.0 * k) & (t < 60.0 * (k + 1)))
    stamps = np.concatenate([p.joint_states.stamps_ns for p in parts])
    assert np.array_equal(stamps, whole.joint_states.stamps_ns)
    assert np.array_equal(np.concatenate([p.joint_states.position for p in parts]), whole.joint_states.position)
    assert np.array_equal(np.concatenate([p.reference.stamps_ns for p in parts]), whole.reference.stamps_ns)
    assert np.array_equal(np.concatenate([p.topic("/clock").stamps_ns for p in parts]),
                          whole.topic("/clock").stamps_ns)
    assert parts[-1].diagnostics == whole.diagnostics and parts[0].run_info == whole.run_info


def test_a_late_copy_of_a_step_handed_on_is_left_out_and_counted(long_bag):
    path, x, _, _ = long_bag
    passing = Chunked(path, 27.0)             # [54, 81) s is handed on at 82 s, just before the copy of 80 s
    parts = list(passing)
    assert passing.late == 1 and sum(p.joint_states.duplicates for p in parts) == 0
    at_80 = next(p for p in parts if 80.0 in p.joint_states.t)
    row = int(np.nonzero(at_80.joint_states.t == 80.0)[0][0])
    assert np.array_equal(at_80.joint_states.position[row], x[400, 0::2])      # the first copy
    together = Chunked(path, 60.0)            # the copy comes while its stretch is still open: a duplicate
    assert sum(p.joint_states.duplicates for p in together) == 1 and together.late == 0


def test_a_recording_of_one_stretch_is_the_whole(tmp_path):
    path = write_bag(tmp_path / "run")
    (part,) = chunks(path, 60.0)
    whole = load(path)
    assert part.raw == whole.raw and list(part.raw) == list(whole.raw)
    assert (part.run_info, part.design, part.diagnostics, part.topic_types) == \
        (whole.run_info, whole.design, whole.diagnostics, whole.topic_types)
    assert (part.truncated, part.truncation_reason) == (whole.truncated, whole.truncation_reason)


def test_a_stretch_must_last(tmp_path):
    with pytest.raises(ValueError, match="chunk_s = 0 is invalid: allowed > 0 s"):
        Chunked(tmp_path, 0)


def test_a_recording_without_steps_is_one_empty_stretch(tmp_path):
    from arm_recording.bag_writer import BagWriter
    from arm_recording.qos_profiles import qos_profiles_yaml
    from known_bags import _string
    w = BagWriter(tmp_path / "run", 1024)
    w.add_topic("/joint_states", "sensor_msgs/msg/JointState", qos_profiles_yaml())
    w.add_topic("/arm/controller_design", "std_msgs/msg/String", qos_profiles_yaml())
    w.write("/arm/controller_design", _string('{"K": 1}'), 5, 5)
    w.close()
    (part,) = chunks(tmp_path / "run")
    assert part.design == {"K": 1} and not part.has("/joint_states") and part.raw == {"/joint_states": []}


def test_the_default_stretch_is_a_minute_and_any_positive_length_is_one(long_bag):
    path = long_bag[0]
    parts = list(chunks(path))
    assert [p.joint_states.t.max() for p in parts] == [59.8, 119.8, 150.0]
    assert len(list(chunks(path, 0.5))) == 301        # shorter than a second is allowed: a step every 0.2 s


def test_more_says_whether_the_recording_goes_on_past_the_stretch_handed_on(long_bag, tmp_path):
    path = long_bag[0]
    passing = Chunked(path, 60.0)
    assert passing.more is False
    said = [passing.more for _ in passing]
    assert said == [True, True, False]
    first, more = first_stretch(path, 60.0)
    assert more is True and first.joint_states.t.max() == 59.8 and first.joint_states.t.min() == 0.0
    short = write_bag(tmp_path / "short")
    first, more = first_stretch(short, 60.0)
    assert more is False and first.raw == load(short).raw


def test_a_stretch_waits_its_margin_of_simulated_time_before_it_is_handed_on(long_bag, monkeypatch):
    path, x, _, _ = long_bag
    monkeypatch.setattr(recording_chunks, "MARGIN_S", 3.0)   # [54, 81) s waits for 84 s: the copy at 82 s is in time
    passing = Chunked(path, 27.0)
    parts = list(passing)
    assert passing.late == 0 and sum(p.joint_states.duplicates for p in parts) == 1


def test_nothing_after_a_late_copy_is_lost(long_bag):
    path = long_bag[0]
    parts = list(Chunked(path, 27.0))
    stamps = np.concatenate([p.joint_states.stamps_ns for p in parts])
    assert np.array_equal(stamps, load(path).joint_states.stamps_ns) and len(stamps) == 751


def test_a_stretch_of_no_length_is_refused_in_one_line(tmp_path):
    with pytest.raises(ValueError, match=r"^chunk_s = -1 is invalid: allowed > 0 s$"):
        Chunked(tmp_path, -1)


def write_odd_bag(path):
    """States once a second at 0..9 s; a message too short for a stamp logged after the 0 s and the 5 s states;
    a 12-byte one (a stamp, no more) of 9 s after the 5 s state; a reference stamped 9 s logged early; two
    copies of the 0 s state logged at the end."""
    from arm_common.cdr import encode_joint_state, encode_trajectory
    from arm_recording.bag_writer import BagWriter
    from arm_recording.qos_profiles import qos_profiles_yaml
    state = lambda s: encode_joint_state(s * 10**9, ("q",), [float(s)])   # noqa: E731
    w = BagWriter(path, 1024)
    w.add_topic("/joint_states", "sensor_msgs/msg/JointState", qos_profiles_yaml())
    w.add_topic("/arm/reference", "trajectory_msgs/msg/JointTrajectory", qos_profiles_yaml())
    log = iter(range(1, 100))
    for s in range(10):
        w.write("/joint_states", state(s), next(log), 0)
        if s == 0:
            w.write("/joint_states", b"\x00\x01\x00\x00\x05", next(log), 0)
            w.write("/arm/reference", encode_trajectory(9 * 10**9, ("q",), [0.0], [0.0]), next(log), 0)
        if s == 5:
            w.write("/joint_states", b"\x00\x01\x00\x00\x05", next(log), 0)
            w.write("/joint_states", state(9)[:12], next(log), 0)
    for _ in range(2):
        w.write("/joint_states", state(0), next(log), 0)
    w.close()
    return path


def test_a_message_without_a_stamp_goes_to_the_first_stretch_still_open_and_late_copies_are_all_counted(tmp_path):
    path = write_odd_bag(tmp_path / "odd")
    passing = Chunked(path, 2.0)               # [0, 2), [2, 4), ...; the 5 s state hands on [0, 2) and [2, 4)
    parts = list(passing)
    assert [p.joint_states.t.tolist() for p in parts] == [[0.0, 1.0], [2.0, 3.0], [4.0, 5.0], [6.0, 7.0], [8.0, 9.0]]
    assert [p.joint_states.malformed for p in parts] == [1, 0, 1, 0, 1]   # 0 s: the first; 5 s: [4, 6); 9 s: its own
    assert passing.late == 2                   # the copies of 0 s, and nothing else
    assert parts[-1].reference.t.tolist() == [9.0] and [len(p.reference) for p in parts[:-1]] == [0, 0, 0, 0]
