"""After a run: the bag its recorder did not close is made complete again, and a recorder that failed fails the run.

A killed recorder leaves no MCAP summary: `arm_recording.reindex` rewrites the bag whole (the original kept).
Whether the recorder failed is the bag's to say: a recorder that shares the sim's process exits with the sim's
code, so only a recorder alone in its process is judged by its exit code too.
"""
from __future__ import annotations

from pathlib import Path

from arm_bringup.process_watch import describe_exit
from arm_common.errors import EXIT_INTERRUPTED, EXIT_RECORDING, ArmError


def repair_bag(bag_dir: Path) -> tuple[str, Path | None, str]:
    """(what the bag had lost, the reindexed bag or None when it was complete, why it could not be repaired)."""
    from arm_recording.reindex import reindex
    if not (bag_dir / f"{bag_dir.name}_0.mcap").exists():
        return "no recording", None, ""
    try:
        lost, reindexed = reindex(bag_dir)
    except ArmError as err:   # no room to reindex (a full disk): the bag stays as the recorder left it
        return "", None, str(err)
    return lost, reindexed, ""


def recorder_verdict(rec, lost: str, reindexed: Path | None, code: int, message: str) -> tuple[int, str]:
    """The run's (exit code, message) once the recorder's process `rec` has ended and its bag was repaired."""
    who = "recorder" if rec.name == "recorder" else f"recorder (in {rec.label})"
    if rec.stopped_as_asked():
        if reindexed is not None:   # stopped while still starting, before it could close the bag
            message += f"\n{who} stopped before it closed the bag; bag reindexed: {lost}"
    elif reindexed is not None or (len(rec.nodes) == 1 and rec.exit_code not in (0, EXIT_INTERRUPTED)):
        code = code or EXIT_RECORDING
        message += f"\n{who} failed ({describe_exit(rec.exit_code)})" + (f"; bag reindexed: {lost}" if lost else "")
    return code, message


def check_recording(rec, bag_dir: Path, code: int, message: str) -> tuple[int, str]:
    """Repair the bag where it needs it, and judge the recorder: the run's (exit code, message)."""
    lost, reindexed, trouble = repair_bag(bag_dir)
    if trouble:
        message += f"\n{trouble}"
    return recorder_verdict(rec, lost, reindexed, code, message)
