"""Integration tests start the real executables as separate processes over real DDS (loopback only)."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]


def topic_counts(bag) -> dict:
    """Messages per topic, from the bag's metadata.yaml (checked against the MCAP by `validate_bag`)."""
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}


def recorded_joint_states(bag):
    """/joint_states of a recording as arrays, the first copy of each stamp (a re-sent state is recorded twice)."""
    from arm_recording.bag_reader import joint_state_arrays, read_bag
    return joint_state_arrays(read_bag(bag, topics=["/joint_states"]), "/joint_states")


def twin_joint_states(system_name: str, nodes: list):
    """(joint names, stamps [ns], position, velocity) that the twin of a run's resolved nodes measures: each state
    through the system's plant (`measure`, with the current applied over the step before), as the sim publishes it;
    any system, without knowing its state layout. (The twin is System.simulate's, without resolving again.)"""
    import numpy as np
    from arm_common import system
    arm_system = system.get(system_name)
    run = arm_system.load("twin")(nodes)
    sim = next(n for n in nodes if n.name == "sim").params
    plant = arm_system.make_plant(sim)
    applied = [np.zeros(len(plant.motor_names))] + list(run.current)
    measured = [plant.measure(x, current) for x, current in zip(run.x, applied)]
    stamps = np.arange(len(run.x), dtype=np.int64) * int(round(sim["Ts"] * 1e9))
    return (list(plant.joint_names), stamps, np.array([m[0] for m in measured]), np.array([m[1] for m in measured]))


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


def arm(*args, timeout=600, env=None, check=True):
    """Run the `arm` command line as a user would (a separate process)."""
    e = dict(os.environ)
    e.pop("ROS_DOMAIN_ID", None)   # `arm run` would use it: each test's runs lease their own
    e.update(env or {})
    proc = subprocess.run([sys.executable, "-m", "arm_bringup.cli", *args], capture_output=True, text=True,
                          timeout=timeout, env=e, cwd=REPO)
    if check and proc.returncode != 0:
        raise AssertionError(f"arm {' '.join(args)} exited {proc.returncode}\n{proc.stdout}\n{proc.stderr}")
    return proc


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


def validate_bag(bag_dir: Path) -> None:
    """Every recording a test makes must open with rosbags and with our reader, with matching counts."""
    from rosbags.highlevel import AnyReader
    from arm_recording.bag_reader import read_bag
    ours = read_bag(bag_dir, topics=[])
    assert not ours.truncated, f"{bag_dir}: {ours.truncation_reason}"
    meta = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    with AnyReader([bag_dir]) as reader:
        counted = sum(1 for _ in reader.messages())
    assert counted == meta["message_count"], f"{bag_dir}: rosbags read {counted}, metadata says {meta['message_count']}"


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


def assert_refused_before_start(proc, out: Path) -> None:
    """A launch refused for a bad setting: exit 2, and neither the bag nor the run's work folder exists."""
    assert proc.returncode == 2, proc.stderr
    assert not out.exists() and not (out.parent / f".{out.name}.run").exists()
