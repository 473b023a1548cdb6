"""What the integration tests share: running `arm` as a user does, reading and validating a recording, and the
twin's states for a bit-for-bit comparison."""
import os
import subprocess
import sys
from pathlib import Path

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


def assert_refused_before_start(proc, out: Path) -> None:
    """A launch refused for a bad setting: exit 2, and neither the bag nor the run's work folder exists."""
    assert proc.returncode == 2, proc.stderr
    assert not out.exists() and not (out.parent / f".{out.name}.run").exists()


def strict_json(text: str, where: str):
    """`text` parsed as RFC 8259 JSON: Python's NaN and Infinity tokens refused, naming `where`."""
    import json

    def refuse(token):
        raise AssertionError(f"{where}: {token} is not JSON: {text[:200]}")
    return json.loads(text, parse_constant=refuse)


def json_strings_of(bag_dir: Path) -> int:
    """Parse every JSON text a recording holds with a strict parser: every std_msgs/String message (but the
    URDF on /robot_description) and every value of its metadata records. Returns how many were parsed."""
    from arm_recording.bag_reader import read_bag
    bag = read_bag(bag_dir)
    texts = [(f"{topic} message", msg.data) for topic, items in bag.messages.items()
             if bag.topic_types.get(topic) == "std_msgs/msg/String" and topic != "/robot_description"
             for _, msg in items]
    texts += [(f"metadata {r.name}[{k}]", v) for r in bag.metadata if r.name == "arm_run" for k, v in r.data.items()]
    for where, text in texts:
        strict_json(text, f"{bag_dir} {where}")
    return len(texts)
