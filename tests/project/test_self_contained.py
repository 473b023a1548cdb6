"""Nothing in the repository points outside it: the team's notes beside the checkout are not shipped with it."""
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
# Written in pieces, so that this file does not match itself.
OUTSIDE = [b"../" + b"shared", b"shared/" + b"DESIGN.md", b"ROS_" + b"NOTES"]


def repository_files() -> list[Path]:
    """Every file git tracks, and the new ones it would (not ignored), outside .git."""
    try:
        listed = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=REPO,
                                capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [REPO / name for name in dict.fromkeys(listed.decode().split("\0")) if name]


def test_no_file_mentions_the_notes_outside_the_repository():
    offending = []
    for path in repository_files():
        if not path.is_file():
            continue                                   # deleted, not yet committed
        text = path.read_bytes()
        offending += [f"{path.relative_to(REPO)}: {needle.decode()}" for needle in OUTSIDE if needle in text]
    assert not offending, "files that point outside the repository:\n" + "\n".join(offending)

