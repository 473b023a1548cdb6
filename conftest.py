"""Test setup shared by the whole suite.

Each package's unit tests (src/<package>/test/, one file per module: test_<module>.py) import the packages
straight from `src/`, so they need neither ROS nor a colcon build; tests/integration starts the installed
executables as a user would; tests/project checks the repository as a whole.
"""
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent
sys.path.insert(0, str(REPO / "tests" / "support"))   # recordings with known contents, for many packages' tests
for package_dir in sorted((REPO / "src").iterdir()):
    if (package_dir / "package.xml").exists() and str(package_dir) not in sys.path:
        sys.path.insert(0, str(package_dir))


@pytest.fixture
def small_disk(tmp_path, request):
    """A tmpfs of the size the test's `disk_size` marker names (default 1m), to fill up; skips where mounting
    is not permitted (the tests run as root here)."""
    marker = request.node.get_closest_marker("disk_size")
    disk = tmp_path / "disk"
    disk.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={marker.args[0] if marker else '1m'}", "tmpfs",
                              str(disk)], capture_output=True, text=True)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.strip() or mounted.returncode}")
    yield disk
    subprocess.run(["umount", "-l", str(disk)], check=False)


def streamed_message_count(path) -> int:
    """The messages a streaming reader finds in an MCAP that may end without its summary (a cut recording)."""
    from mcap.exceptions import EndOfFile
    from mcap.records import Message
    from mcap.stream_reader import StreamReader
    n = 0
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f).records:
                n += isinstance(record, Message)
        except EndOfFile:
            pass
    return n


@pytest.fixture
def count_streamed_messages():
    return streamed_message_count
