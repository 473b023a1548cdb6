"""The `arm` command's error boundary: every failure is one short line, never a traceback.

Exit codes (the README lists them):
  0 done · 1 internal error (its traceback goes to a log file whose path is printed) · 2 bad input (a setting, a
  file, a path) · 3 the run diverged · 4 a node failed or stopped answering · 5 a recording fault (the disk,
  the recorder) · 130 interrupted (SIGINT, SIGTERM or SIGHUP)
"""
from __future__ import annotations

import os
import signal
import sys
import time
import traceback
from pathlib import Path

EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3
EXIT_NODE_FAILED = 4
EXIT_RECORDING = 5
EXIT_INTERRUPTED = 130

# The launcher sends it to a process that did not stop in time, just before it kills it: every thread's Python
# stack then goes to stderr, the process's log, and says where it hung (node_runtime.dump_stacks_on_request).
STACKS_SIGNAL = signal.SIGUSR1

# Where a launched process writes its exit code once its work is done (the bag closed, the nodes closed) and
# only the middleware's release is left. Fast DDS has hung in that release, rarely (a participant's or a QoS
# event's destruction), and a launcher that must kill the process then keeps the code it had.
EXIT_CODE_FILE_VARIABLE = "ARM_EXIT_CODE_FILE"
# What a node stopped by a signal exits with, when its starter asks for another code than 130: `ros2 launch`
# logs every non-zero exit as an [ERROR], and a Ctrl-C there is the user's own stop (the launch files ask 0).
INTERRUPTED_EXIT_CODE_VARIABLE = "ARM_INTERRUPTED_EXIT_CODE"


def process_exit_code(code: int, environ=os.environ) -> int:
    """`code`, but 130 (stopped by a signal) as INTERRUPTED_EXIT_CODE_VARIABLE asks (a number 0-255)."""
    asked = environ.get(INTERRUPTED_EXIT_CODE_VARIABLE, "")
    if code != EXIT_INTERRUPTED or not asked.isdigit() or int(asked) > 255:
        return code
    return int(asked)


def announce_exit_code(code: int) -> None:
    """Write `code` where the launcher asked for it (nothing when the process was not launched by ours)."""
    path = os.environ.get(EXIT_CODE_FILE_VARIABLE)
    if path:
        try:
            Path(path).write_text(f"{code}\n")
        except OSError:
            pass


def announced_exit_code(path: Path) -> int | None:
    try:
        return int(path.read_text())
    except (OSError, ValueError):
        return None


class ArmError(Exception):
    """A failure the user can act on: `message` says what and what to do; `exit_code` is one of the above."""

    def __init__(self, message: str, exit_code: int = EXIT_BAD_INPUT):
        super().__init__(message)
        self.exit_code = exit_code


class Interrupted(ArmError):
    """SIGINT, SIGTERM or SIGHUP stopped the work: `message` says what was kept and how to go on (exit 130)."""

    def __init__(self, message: str):
        super().__init__(message, EXIT_INTERRUPTED)


class RecordingUnreadable(ArmError):
    """A path that holds no readable recording: not MCAP, empty, or a folder without one (exit 2)."""


def log_dir() -> Path:
    return Path(os.environ.get("ARM_LOG_DIR", Path.home() / ".cache" / "arm" / "logs"))


def write_traceback(command: str) -> Path | None:
    """The current exception's traceback in a log file of its own; None when no log can be written."""
    try:
        directory = log_dir()
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / f"arm-{command}-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.log"
        path.write_text(f"arm {' '.join(sys.argv[1:])}\n\n{traceback.format_exc()}")
        return path
    except OSError:
        return None


def describe_os_error(err: OSError) -> str:
    where = f" {err.filename}" if err.filename else ""
    return f"{err.strerror or err}:{where}" if err.strerror else str(err)


def _unreadable_recording_errors() -> list[type]:
    """The MCAP reader's own errors (a corrupt file): bad input, not an internal error."""
    try:
        from mcap.exceptions import McapError
        return [McapError]
    except ImportError:
        return []


def run_guarded(command: str, func) -> int:
    """Run `func()` (an `arm` subcommand) and turn any exception into one line on stderr and an exit code."""
    try:
        return func()
    except KeyboardInterrupt:
        print(f"arm {command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:   # `arm list | head`: the reader left, nothing is wrong
        sys.stdout = open(os.devnull, "w")
        return 0
    except Interrupted as err:
        print(f"arm {command}: interrupted: {err}", file=sys.stderr)
        return err.exit_code
    except ArmError as err:
        print(f"arm {command}: error: {err}", file=sys.stderr)
        return err.exit_code
    except tuple(_unreadable_recording_errors()) as err:
        print(f"arm {command}: error: the recording cannot be read: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as err:
        code = EXIT_RECORDING if getattr(err, "errno", None) == 28 else EXIT_BAD_INPUT   # ENOSPC
        print(f"arm {command}: error: {describe_os_error(err)}", file=sys.stderr)
        return code
    except Exception as err:  # the boundary: whatever it is, the user sees one line and where the details are
        log = write_traceback(command)
        where = f"; the traceback is in {log}" if log else ""
        print(f"arm {command}: internal error: {type(err).__name__}: {err}{where}", file=sys.stderr)
        return EXIT_INTERNAL
