"""After a run: a bag its recorder left without a summary is reindexed, and how the recorder's end and the bag's
state decide the run's code (arm_bringup.recording_check), with bags of known contents."""
import signal
import types
from pathlib import Path

import pytest

from arm_bringup import recording_check
from arm_bringup.recording_check import check_recording, recorder_verdict, repair_bag
from arm_bringup.run_process import RunProcess
from arm_common.errors import EXIT_RECORDING, ArmError


@pytest.fixture
def complete_bag(tmp_path):
    from known_bags import write_bag
    return write_bag(tmp_path / "run")


@pytest.fixture
def killed_bag(complete_bag):
    """The bag as a SIGKILLed recorder leaves it: its MCAP without the summary and footer."""
    mcap = complete_bag / "run_0.mcap"
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) * 2 // 3])
    return complete_bag


def recorder(code, asked=False, name="recorder", nodes=("recorder",)):
    """The recorder's process as it ended (only its return code is read)."""
    return RunProcess(name, nodes, types.SimpleNamespace(returncode=code, pid=0), Path("recorder.log"),
                      asked_to_stop=asked)


def test_a_folder_without_the_recording_is_said_so(tmp_path):
    (tmp_path / "run").mkdir()
    assert repair_bag(tmp_path / "run") == ("no recording", None, "")


def test_a_complete_bag_is_left_as_it_is(complete_bag):
    before = (complete_bag / "run_0.mcap").read_bytes()
    assert repair_bag(complete_bag) == ("", None, "")
    assert (complete_bag / "run_0.mcap").read_bytes() == before


def test_a_killed_recorders_bag_is_reindexed_and_says_what_it_lost(killed_bag):
    lost, reindexed, trouble = repair_bag(killed_bag)
    assert reindexed == killed_bag and trouble == ""
    assert lost.startswith("file ends inside a ") and lost.endswith(" bytes present)")   # the reader's reason
    assert (killed_bag / "run_0.mcap.truncated").is_file()
    assert repair_bag(killed_bag) == ("", None, "")     # complete now


def test_a_bag_that_cannot_be_reindexed_stays_and_the_reason_is_kept(killed_bag, monkeypatch):
    import arm_recording.reindex

    def full_disk(path):
        raise ArmError("cannot reindex: No space left on device", EXIT_RECORDING)
    monkeypatch.setattr(arm_recording.reindex, "reindex", full_disk)
    assert repair_bag(killed_bag) == ("", None, "cannot reindex: No space left on device")
    rec = recorder(-signal.SIGKILL)
    assert check_recording(rec, killed_bag, 0, "run complete") == (
        EXIT_RECORDING, "run complete\ncannot reindex: No space left on device\nrecorder failed (killed by SIGKILL)")


def test_a_recorder_stopped_as_asked_with_a_closed_bag_adds_nothing():
    for code in (0, 130, -signal.SIGTERM):
        assert recorder_verdict(recorder(code, asked=True), "", None, 0, "run complete") == (0, "run complete")


def test_a_recorder_stopped_before_it_closed_the_bag_says_so_without_failing():
    rec = recorder(130, asked=True)
    assert recorder_verdict(rec, "no summary", Path("bag"), 130, "interrupted by SIGINT") == (
        130, "interrupted by SIGINT\nrecorder stopped before it closed the bag; bag reindexed: no summary")


def test_a_recorder_that_failed_alone_in_its_process_fails_the_run():
    assert recorder_verdict(recorder(-signal.SIGKILL), "", None, 0, "run complete") == (
        EXIT_RECORDING, "run complete\nrecorder failed (killed by SIGKILL)")
    assert recorder_verdict(recorder(1, asked=True), "", None, 0, "run complete") == (
        EXIT_RECORDING, "run complete\nrecorder failed (exit code 1)")


def test_a_bag_that_needed_reindexing_is_a_recording_fault_unless_the_run_had_failed_already():
    assert recorder_verdict(recorder(0), "lost 3 chunks", Path("bag"), 0, "run complete") == (
        EXIT_RECORDING, "run complete\nrecorder failed (exit code 0); bag reindexed: lost 3 chunks")
    assert recorder_verdict(recorder(-9), "lost", Path("bag"), 4, "node 'sim' ended") == (
        4, "node 'sim' ended\nrecorder failed (killed by SIGKILL); bag reindexed: lost")


def test_a_recorder_in_a_container_is_judged_by_its_bag_not_its_exit_code():
    rec = recorder(4, name="composed", nodes=("recorder", "sim"))
    assert recorder_verdict(rec, "", None, 4, "sim ended the run") == (4, "sim ended the run")
    assert recorder_verdict(rec, "cut", Path("bag"), 0, "x") == (
        EXIT_RECORDING, "x\nrecorder (in container 'composed' (nodes recorder, sim)) failed (exit code 4); "
                        "bag reindexed: cut")
    assert recorder_verdict(recorder(130, name="composed", nodes=("recorder", "sim")), "", None, 0, "x") == (0, "x")


def test_check_recording_repairs_then_judges(killed_bag):
    code, message = check_recording(recorder(-signal.SIGKILL), killed_bag, 0, "run complete")
    assert code == EXIT_RECORDING
    assert message.startswith("run complete\nrecorder failed (killed by SIGKILL); bag reindexed: ")
    assert (killed_bag / "run_0.mcap.truncated").is_file()
    assert recording_check.repair_bag(killed_bag)[1] is None
