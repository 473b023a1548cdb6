"""The `arm` command's error boundary (arm_common.errors): one line per failure, the documented exit codes, and
the exit-code file a launched process leaves for the launcher."""
import errno
import os
import re
import signal
import sys
from pathlib import Path

import pytest

from arm_common import errors
from arm_common.errors import (ArmError, Interrupted, RecordingUnreadable, announce_exit_code, announced_exit_code,
                               describe_os_error, run_guarded)


def test_the_exit_codes_are_the_ones_the_command_line_documents():
    # README's command line: 1 internal, 2 bad input, 3 diverged, 4 a node failed, 5 the recording, 130 interrupted.
    assert (errors.EXIT_INTERNAL, errors.EXIT_BAD_INPUT, errors.EXIT_DIVERGED, errors.EXIT_NODE_FAILED,
            errors.EXIT_RECORDING, errors.EXIT_INTERRUPTED) == (1, 2, 3, 4, 5, 130)
    assert errors.STACKS_SIGNAL == signal.SIGUSR1


def test_an_arm_error_is_bad_input_unless_it_says_otherwise():
    assert ArmError("x").exit_code == 2 and ArmError("x", exit_code=5).exit_code == 5
    assert str(ArmError("the message")) == "the message"
    assert Interrupted("kept 3 runs").exit_code == 130 and isinstance(Interrupted("k"), ArmError)
    assert RecordingUnreadable("not MCAP").exit_code == 2 and isinstance(RecordingUnreadable("r"), ArmError)


def test_a_launched_process_writes_its_exit_code_where_the_launcher_asked(tmp_path, monkeypatch):
    target = tmp_path / "exit-code"
    monkeypatch.setenv("ARM_EXIT_CODE_FILE", str(target))   # the variable the launcher sets
    announce_exit_code(4)
    assert target.read_text() == "4\n" and announced_exit_code(target) == 4


def test_without_the_variable_nothing_is_written_and_an_unwritable_path_is_no_failure(tmp_path, monkeypatch):
    monkeypatch.delenv("ARM_EXIT_CODE_FILE", raising=False)
    monkeypatch.chdir(tmp_path)
    announce_exit_code(3)
    assert list(tmp_path.iterdir()) == []
    monkeypatch.setenv("ARM_EXIT_CODE_FILE", str(tmp_path / "no-such-folder" / "code"))
    announce_exit_code(3)                                       # an OSError, swallowed
    assert list(tmp_path.iterdir()) == []


def test_an_announced_code_that_is_missing_or_garbled_is_none(tmp_path):
    assert announced_exit_code(tmp_path / "never-written") is None
    (tmp_path / "garbled").write_text("four\n")
    assert announced_exit_code(tmp_path / "garbled") is None
    (tmp_path / "code").write_text("130\n")
    assert announced_exit_code(tmp_path / "code") == 130


def test_the_log_folder_is_arm_log_dir_else_the_users_cache(monkeypatch, tmp_path):
    monkeypatch.setenv("ARM_LOG_DIR", str(tmp_path))
    assert errors.log_dir() == tmp_path
    monkeypatch.delenv("ARM_LOG_DIR")
    assert errors.log_dir() == Path.home() / ".cache" / "arm" / "logs"


def test_an_os_error_is_described_by_its_reason_and_its_file():
    assert describe_os_error(FileNotFoundError(errno.ENOENT, "No such file or directory", "/x/y")) == \
        "No such file or directory: /x/y"
    assert describe_os_error(OSError(errno.EACCES, "Permission denied")) == "Permission denied:"
    assert describe_os_error(OSError("no reason given")) == "no reason given"


def guarded(raise_this):
    def func():
        raise raise_this
    return func


def test_success_returns_the_commands_own_code():
    assert run_guarded("list", lambda: 0) == 0 and run_guarded("list", lambda: 3) == 3


@pytest.mark.parametrize("failure,code,line", [
    (KeyboardInterrupt(), 130, "arm run: interrupted"),
    (Interrupted("3 of 5 runs kept"), 130, "arm run: interrupted: 3 of 5 runs kept"),
    (ArmError("setting 'x' = 1 is invalid", exit_code=4), 4, "arm run: error: setting 'x' = 1 is invalid"),
    (RecordingUnreadable("/b: no MCAP"), 2, "arm run: error: /b: no MCAP"),
    (FileNotFoundError(errno.ENOENT, "No such file or directory", "/b/c"), 2,
     "arm run: error: No such file or directory: /b/c"),
    (OSError(errno.ENOSPC, "No space left on device", "/bags/run"), 5,
     "arm run: error: No space left on device: /bags/run"),
])
def test_each_failure_is_one_line_and_its_exit_code(failure, code, line, capsys):
    assert run_guarded("run", guarded(failure)) == code
    captured = capsys.readouterr()
    assert captured.err == line + "\n" and captured.out == ""


def test_a_corrupt_recording_is_bad_input_not_an_internal_error(capsys):
    from mcap.exceptions import InvalidMagic
    assert run_guarded("analyze", guarded(InvalidMagic(b"xxxx"))) == 2
    assert capsys.readouterr().err.startswith("arm analyze: error: the recording cannot be read: ")


def test_without_the_mcap_reader_its_errors_are_not_looked_for(monkeypatch):
    monkeypatch.setitem(sys.modules, "mcap.exceptions", None)   # import fails
    assert errors._unreadable_recording_errors() == []


def test_a_reader_that_left_is_no_error(monkeypatch):
    """`arm list | head`: stdout goes to /dev/null so that Python's own flush at exit is quiet too."""
    monkeypatch.setattr(sys, "stdout", sys.stdout)
    assert run_guarded("list", guarded(BrokenPipeError())) == 0
    assert sys.stdout.name == os.devnull
    sys.stdout.close()


def test_an_internal_error_is_one_line_naming_the_log_that_holds_its_traceback(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("ARM_LOG_DIR", str(tmp_path / "logs"))
    monkeypatch.setattr(sys, "argv", ["arm", "run", "flex2-point"])
    assert run_guarded("run", guarded(KeyError("a bug"))) == 1
    line = capsys.readouterr().err
    (log,) = (tmp_path / "logs").iterdir()
    assert line == f"arm run: internal error: KeyError: 'a bug'; the traceback is in {log}\n"
    assert re.fullmatch(rf"arm-run-\d{{8}}-\d{{6}}-{os.getpid()}\.log", log.name)
    text = log.read_text()
    assert text.startswith("arm run flex2-point\n\nTraceback") and "KeyError: 'a bug'" in text


def test_an_internal_error_without_a_writable_log_still_is_one_line(tmp_path, monkeypatch, capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setenv("ARM_LOG_DIR", str(blocker / "logs"))   # under a file: mkdir fails
    assert run_guarded("sweep", guarded(ZeroDivisionError("x"))) == 1
    assert capsys.readouterr().err == "arm sweep: internal error: ZeroDivisionError: x\n"
    assert errors.write_traceback("sweep") is None


def test_a_stopped_process_exits_with_the_code_its_starter_asks_for_and_any_other_code_is_kept():
    from arm_common.errors import INTERRUPTED_EXIT_CODE_VARIABLE as VAR, process_exit_code
    assert VAR == "ARM_INTERRUPTED_EXIT_CODE"
    assert process_exit_code(130, {}) == 130                 # arm run's own launcher reads 130
    assert process_exit_code(130, {VAR: "0"}) == 0           # ros2 launch: a Ctrl-C is no [ERROR]
    assert process_exit_code(130, {VAR: "255"}) == 255
    for bad in ("", "-1", "256", "zero"):
        assert process_exit_code(130, {VAR: bad}) == 130
    for code in (0, 2, 3, 4, 5, 1):
        assert process_exit_code(code, {VAR: "0"}) == code   # a failure is never hidden
