"""Integration tests start the real executables as separate processes over real DDS (loopback only)."""
import os
import shutil
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))   # the tests import their shared helpers (stack_helpers, injector)
from stack_helpers import validate_bag  # noqa: E402


def pytest_collection_modifyitems(config, items):
    if shutil.which("recorder") is None and not _installed("arm_recording", "recorder"):
        skip = pytest.mark.skip(reason="workspace not built/sourced: run the tests with ./arm test")
        for item in items:
            if "integration" in str(item.fspath):
                item.add_marker(skip)


def _installed(package, exe):
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix and (Path(prefix) / "lib" / package / exe).is_file():
            return True
    return False


@pytest.fixture
def bags(tmp_path):
    return tmp_path


@pytest.fixture
def free_domain():
    """A ROS_DOMAIN_ID nobody else uses for the test's length (the launcher's own lease)."""
    from arm_bringup.launcher import DomainLease
    lease = DomainLease()
    yield lease.domain
    lease.release()


@pytest.fixture(autouse=True)
def every_recording_is_valid(request, tmp_path):
    yield
    if request.node.get_closest_marker("allow_truncated"):
        return
    for meta in tmp_path.rglob("metadata.yaml"):
        validate_bag(meta.parent)


@pytest.fixture
def run_domain():
    """A free ROS_DOMAIN_ID handed to a run (ARM_ROS_DOMAIN_ID) that the test also joins, e.g. to inject."""
    from arm_bringup.launcher import DomainLease
    lease = DomainLease()
    lease.release()
    return lease.domain
