"""A reader that joins a running stack late, with the QoS `ros2 topic echo` picks when given no flags, gets the
live stream at once: no history replayed under it, no message-lost event, stamps that only go forward.
The run it joined still records every step (the recording is validated after the test)."""
import importlib.util

from stack_helpers import REPO


def late_reader_module():
    spec = importlib.util.spec_from_file_location("late_reader", REPO / "benchmarks" / "late_reader.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_late_reader_with_echos_qos_gets_the_live_stream_and_loses_nothing(tmp_path, run_domain):
    late = late_reader_module()
    # Past 1 500 steps: a transient-local history of the writers' depth (1 000) would be full by then.
    got, run = late.join_late(tmp_path / "run", run_domain, duration=4.0, after_steps=1500, listen_s=1.5)
    assert run.returncode == 0, late.run_output(tmp_path / "run")
    assert (got["reliability"], got["durability"]) == ("reliable", "volatile")   # what echo chose from the writers
    assert got["messages"] > 0, got
    assert got["lost_events"] == 0, got
    # The stamps only go forward (a depth-5 reader may skip samples when its callbacks fall behind, as echo's
    # does; it is never handed old ones).
    assert min(got["stamp_steps_ns"]) > 0, got
    assert got["first_stamp_ns"] >= 1500 * 1_000_000, got   # not step 0's history: the present


def test_a_reader_outside_a_container_gets_the_topics_its_nodes_pass_in_process(tmp_path, run_domain):
    # Composed, /joint_states reaches the controllers, the driver and the recorder in-process
    # (arm_common.intra_process); a reader outside the container still gets it over DDS once it matches.
    late = late_reader_module()
    # Composed steps at 2 000-2 600 a second, and the sim's progress line that says step 1 500 is passed comes
    # every 0.5 s: a 4 s run could end before the reader had matched (it did, in CI).
    got, run = late.join_late(tmp_path / "run", run_domain, duration=10.0, after_steps=1500, listen_s=1.5,
                              layout="composed")
    assert run.returncode == 0, late.run_output(tmp_path / "run")
    assert got["messages"] > 0 and got["lost_events"] == 0, got
    assert min(got["stamp_steps_ns"]) > 0 and got["first_stamp_ns"] >= 1500 * 1_000_000, got
