"""A recording describes its own run: the nodes publish it on /arm/run_description, so a stack started by hand
(the `ros2 run` way, with the exported parameter files), `arm run`, and copies of a bag made topic by topic
with rosbags' rosbag2 writer (MCAP and sqlite3) all give the same report, with no --window and no --system.
The nodes stopped with SIGINT once the sim has ended the run exit 0 (what `ros2 launch` asks of them)."""
import os
import signal
import subprocess
from pathlib import Path

import pytest

from arm_analysis import load
from arm_bringup import params_export

from stack_helpers import arm

SETTINGS = {"controller": "pd", "duration": 1.0}
# What a report computes from the recording alone (the wall-clock figures and counters of retries apart).
COMPARED = ("scenario", "system", "controller", "settings", "window", "window_note", "errors", "currents", "steps",
            "parameter_changes")


def executable(package: str, name: str) -> str:
    for prefix in os.environ["AMENT_PREFIX_PATH"].split(os.pathsep):
        path = Path(prefix) / "lib" / package / name
        if path.is_file():
            return str(path)
    pytest.skip(f"{package}/{name} is not installed: build with ./arm build")


def run_by_hand(folder: Path, domain: int) -> Path:
    """Every node as `ros2 run <pkg> <exe> --ros-args -r __node:=<name> --params-file <file>` would start it,
    each in its own process group; once the sim exits the others get SIGINT, and each must exit 0."""
    specs = params_export.node_specs("flex2-point", SETTINGS)
    params = dict(zip((s.name for s in specs), params_export.export("flex2-point", folder / "params", SETTINGS)))
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    procs = {}
    try:
        for spec in specs:
            cmd = [executable(spec.package, spec.executable), "--ros-args", "-r", f"__node:={spec.name}",
                   "--params-file", str(params[spec.name])]
            procs[spec.name] = subprocess.Popen(cmd, cwd=folder, env=env, start_new_session=True,
                                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        assert procs["sim"].wait(timeout=300) == 0, procs["sim"].stderr.read()
        for name, p in procs.items():
            if name != "sim":
                os.killpg(p.pid, signal.SIGINT)
        codes = {name: p.wait(timeout=60) for name, p in procs.items()}
    finally:
        for p in procs.values():
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
    assert codes == dict.fromkeys(procs, 0), codes
    return folder / params_export.default_bag("flex2-point")


def copy_topic_by_topic(bag: Path, out: Path, storage: str) -> Path:
    """What a tool that copies topics makes of a bag: rosbags' rosbag2 writer, no metadata records."""
    from rosbags.rosbag2 import Reader, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}[storage]
    with Reader(bag) as reader, Writer(out, version=9, storage_plugin=plugin) as writer:
        connections = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=store,
                                                   offered_qos_profiles=c.ext.offered_qos_profiles)
                       for c in reader.connections}
        for connection, t, data in reader.messages():
            writer.write(connections[connection.id], t, data)
    return out


def test_every_way_of_starting_or_copying_a_run_gives_the_same_report(bags, free_domain):
    by_hand = run_by_hand(bags / "by_hand", free_domain)
    arm("run", "flex2-point", "--no-plots", "--out", str(bags / "arm_run"),
        *(a for k, v in SETTINGS.items() for a in ("--set", f"{k}={v}")))
    reports = {"by hand": load(by_hand).report(), "arm run": load(bags / "arm_run").report()}
    for storage in ("mcap", "sqlite3"):
        copy = copy_topic_by_topic(by_hand, bags / f"copy_{storage}", storage)
        reports[f"{storage} copy"] = load(copy).report()
    assert any(bags.glob("copy_sqlite3/*.db3"))
    want = {k: reports["arm run"][k] for k in COMPARED}
    assert want["scenario"] == "flex2-point" and want["controller"] == "pd" and want["window"] == [0.75, 1.0]
    for name, report in reports.items():
        assert {k: report[k] for k in COMPARED} == want, name
    # A copy is the same recording: its report is the original's in every field.
    assert reports["mcap copy"] == reports["sqlite3 copy"] == reports["by hand"]
