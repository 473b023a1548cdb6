"""The stack as a ROS user starts it, one `ros2 run` at a time: the installed executables with their default
parameters, each in its own process, in any order. The sim's step 0 waits until the nodes that have announced
themselves close the loop and have matched each other's endpoints, and a recorder is among them (its default
`wait_for_nodes=auto`), so whoever comes first the run completes and its recording holds every step from t = 0,
equal bit for bit to the middleware-free twin of the nodes' own recorded parameters.

Two departures from the defaults, neither touching the start: the sim's `duration` (a short run), and the
recorder's `bag` (it has no default place to write)."""
import os
import random
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from arm_analysis import load
from arm_common.system import NodeSpec

from stack_helpers import json_strings_of, recorded_joint_states, twin_joint_states

EXECUTABLES = {"sim": ("arm_sim", "sim"), "reference": ("arm_control", "reference"),
               "lqr_pid": ("arm_control", "lqr_pid"), "feedforward": ("arm_control", "feedforward"),
               "current_driver": ("arm_motor_drive", "current_driver"), "recorder": ("arm_recording", "recorder")}
DURATION_S = 0.2
GAP_S = 0.7   # between two starts: long enough for a node to be up before the next (about 1 s under load)
SHUFFLED = random.Random(30).sample(sorted(EXECUTABLES), len(EXECUTABLES))
ORDERS = {"sim first": ["sim", "reference", "lqr_pid", "feedforward", "current_driver", "recorder"],
          "sim last": ["recorder", "current_driver", "feedforward", "lqr_pid", "reference", "sim"],
          f"shuffled {','.join(SHUFFLED)}": SHUFFLED}


def installed(package: str, name: str) -> str:
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        path = Path(prefix) / "lib" / package / name
        if path.is_file():
            return str(path)
    pytest.skip(f"{package}/{name} is not installed: build with ./arm build")


def command(name: str) -> list[str]:
    args = {"sim": ["-p", f"duration:={DURATION_S}"], "recorder": ["-p", "bag:=bag"]}.get(name)
    return [installed(*EXECUTABLES[name]), *(["--ros-args", *args] if args else [])]


def start_by_hand(order: list[str], folder: Path, domain: int) -> dict[str, int]:
    """Each node started GAP_S after the one before; once the sim exits the others get SIGINT (Ctrl-C).
    Returns every process's exit code."""
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    procs = {}
    try:
        for name in order:
            procs[name] = subprocess.Popen(command(name), cwd=folder, env=env, start_new_session=True,
                                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            time.sleep(GAP_S)
        procs["sim"].wait(timeout=120)
        for name, p in procs.items():
            if name != "sim":
                os.killpg(p.pid, signal.SIGINT)
        return {name: p.wait(timeout=60) for name, p in procs.items()}
    finally:
        for p in procs.values():
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)


def nodes_as_recorded(bag: Path) -> list[NodeSpec]:
    """The run's nodes with the parameters each recorded on /arm/run_description (what the twin needs)."""
    recorded = load(bag).run_info["nodes"]
    return [NodeSpec(*EXECUTABLES[name], name, recorded[name]) for name in EXECUTABLES if name != "recorder"]


@pytest.mark.parametrize("order", ORDERS.values(), ids=ORDERS.keys())
def test_nodes_started_by_hand_in_any_order_run_and_record_every_step(order, tmp_path, free_domain):
    codes = start_by_hand(order, tmp_path, free_domain)
    assert codes == dict.fromkeys(order, 0), codes
    states = recorded_joint_states(tmp_path / "bag")
    steps = round(DURATION_S / 1e-3)   # the sim's default Ts: 1 ms
    joints, stamps, position, velocity = twin_joint_states("flex2", nodes_as_recorded(tmp_path / "bag"))
    assert len(stamps) == steps + 1 and stamps[0] == 0
    assert states.names == joints and np.array_equal(states.stamps_ns, stamps)
    assert np.array_equal(states.position, position) and np.array_equal(states.velocity, velocity)
    assert load(tmp_path / "bag").system == "flex2"   # the sim's default system, as it described itself
    assert json_strings_of(tmp_path / "bag") >= len(order)   # every node's description, strict JSON
