"""What a user names as a recording: a bag directory (its metadata.yaml lists the files), a bare .mcap file, or
a sqlite3 bag (a .db3, or a directory of them).

`recording_files` resolves it and checks that each MCAP file is MCAP at all, so that every command can refuse a
wrong path in one line (RecordingUnreadable, exit 2) before it reads anything.
"""
from __future__ import annotations

from pathlib import Path

from arm_common.errors import RecordingUnreadable

MCAP_MAGIC = b"\x89MCAP0\r\n"


def recording_files(path: Path) -> list[Path]:
    """The .mcap (or .db3) files of a recording, in order; RecordingUnreadable when there is no MCAP recording there."""
    from arm_recording.bag_stream import bag_files
    from arm_recording.sqlite_bag import is_sqlite_bag
    path = Path(path)
    if is_sqlite_bag(path):   # rosbags checks it as it opens it
        return [path] if path.is_file() else sorted(path.glob("*.db3"))
    if path.is_dir():
        try:
            files, _ = bag_files(path)
        except FileNotFoundError as err:
            raise RecordingUnreadable(f"{path} holds no .mcap recording: give a bag directory or a .mcap file") from err
        except ValueError as err:
            raise RecordingUnreadable(str(err)) from err
    elif path.is_file():
        files = [path]
    else:
        raise RecordingUnreadable(f"no recording at {path}: give a bag directory or a .mcap file")
    for f in files:
        with open(f, "rb") as stream:
            head = stream.read(len(MCAP_MAGIC))
        if head != MCAP_MAGIC:
            what = "is empty" if not head else "is not an MCAP file"
            raise RecordingUnreadable(f"{f} {what}: a recording is a bag directory or a .mcap file")
    return files
