"""`arm play`, the 3D view and the live Foxglove server, each against the real processes over real DDS.

- A short run's bag holds the arm's markers and tracking errors at the display rate, paired by stamp.
- `arm play` republishes that bag; a user's subscriber in another process receives the recorded bytes.
- The report's animation has a frame per recorded frame.
- `--set foxglove=true`: a WebSocket client (the `websockets` package) receives /joint_states, and the
  server refuses a client that tries to publish.
"""
import asyncio
import json
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from stack_helpers import REPO, arm

LISTENER = Path(__file__).with_name("replay_listener.py")
PLAYED = {"/clock": "rosgraph_msgs/msg/Clock", "/joint_states": "sensor_msgs/msg/JointState",
          "/arm/markers": "visualization_msgs/msg/MarkerArray", "/arm/controller_design": "std_msgs/msg/String"}


@pytest.fixture(scope="module")
def short_bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay") / "run"
    arm("run", "flex2-point", "--set", "duration=0.1", "--no-plots", "--out", str(out))
    return out


def test_the_bag_holds_the_arm_in_3d_at_the_display_rate(short_bag):
    from arm_recording.bag_reader import read_bag
    from arm_sim.display_frames import display_every
    bag = read_bag(short_bag, topics=["/arm/markers", "/arm/tracking_error", "/arm/reference", "/joint_states"])
    every = display_every(30.0, 1e-3)
    shown = list(range(0, 101, every))                    # steps 0 … 100 of a 0.1 s run at Ts = 1 ms
    error_stamps = [m.header.stamp.nanosec for _, m in bag.messages["/arm/tracking_error"]]
    assert error_stamps == [k * 1_000_000 for k in shown]
    namespaces = [{mk.ns for mk in m.markers} for _, m in bag.messages["/arm/markers"]]
    assert namespaces.count({"links", "motors", "rotor_marks"}) == len(shown)
    assert namespaces.count({"reference"}) == len(shown)
    # The error is x − x̃ of the same stamp: at t = 0, x = 0, so it is minus the reference of step 0.
    ref0 = next(m for _, m in bag.messages["/arm/reference"] if m.header.stamp.nanosec == 0 and
                m.header.stamp.sec == 0)
    error0 = bag.messages["/arm/tracking_error"][0][1]
    np.testing.assert_allclose(error0.position, -np.array(ref0.points[0].positions))
    # The arm drawn is the state's: the tip of the links at the last shown step, from the model's geometry.
    from arm_common import system
    from arm_common.parameters import validate
    from arm_sim.parameters import sim_schema
    state = next(m for _, m in bag.messages["/joint_states"] if m.header.stamp.nanosec == shown[-1] * 1_000_000)
    import yaml
    sim = yaml.safe_load((short_bag / "run" / "params" / "sim.yaml").read_text())["sim"]["ros__parameters"]
    figure_of = system.get("flex2").figure_function(validate(sim_schema("flex2"), sim))
    links = [m for _, m in bag.messages["/arm/markers"] for mk in m.markers if mk.ns == "links"]
    last = next(mk for mk in links[-1].markers if mk.ns == "links")
    np.testing.assert_allclose([[p.x, p.y, p.z] for p in last.points], figure_of(state.position).chain, atol=1e-12)


def test_play_republishes_the_recorded_bytes_to_a_subscriber_in_another_process(short_bag, tmp_path, free_domain):
    from known_bags import raw_messages
    _, messages, _ = raw_messages(short_bag)
    recorded = {t: [data.hex() for _, topic, data in messages if topic == t] for t in PLAYED}
    assert all(recorded.values())
    env = dict(os.environ, ROS_DOMAIN_ID=str(free_domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    out = tmp_path / "received.json"
    listener = subprocess.Popen([sys.executable, str(LISTENER), str(out)] +
                                [f"{t}={ty}={len(recorded[t])}" for t, ty in PLAYED.items()], env=env, cwd=REPO)
    try:
        waits = [a for t in PLAYED for a in ("--wait-for", t)]
        played = arm("play", str(short_bag), "--rate", "2", *waits, env={"ROS_DOMAIN_ID": str(free_domain)})
        assert listener.wait(timeout=180) == 0, "the listener did not receive every message"
    finally:
        if listener.poll() is None:
            listener.kill()
    assert "played" in played.stderr
    received = json.loads(out.read_text())
    for topic in PLAYED:
        assert received[topic] == recorded[topic], topic


def test_the_animation_draws_every_recorded_frame(short_bag, tmp_path):
    from PIL import Image
    from arm_analysis.animation import marker_frames, write_animation
    from arm_recording.bag_reader import read_bag
    frames = marker_frames(read_bag(short_bag, topics=["/arm/markers"]))
    assert [round(t, 3) for t, _ in frames] == [0.0, 0.033, 0.066, 0.099]
    assert all({"links", "motors", "reference"} <= set(f) for _, f in frames)
    gif = write_animation(short_bag, tmp_path / "arm.gif")
    with Image.open(gif) as image:
        assert image.n_frames == len(frames)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def _connect(port: int, run: subprocess.Popen, needed=("/joint_states",)):
    """A Foxglove client of the run's bridge, once it listens: (the connection, serverInfo, the channels, once
    those `needed` are advertised: the server may advertise them in several messages)."""
    import websockets
    for _ in range(1200):    # the server starts with the run's processes
        if run.poll() is not None:
            raise AssertionError(f"the run ended (exit {run.returncode}) before a client could connect")
        try:
            ws = await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"])
            break
        except OSError:
            await asyncio.sleep(0.1)
    else:
        raise AssertionError("the Foxglove server never accepted a connection")
    info, channels = json.loads(await ws.recv()), {}
    while not set(needed) <= set(channels):
        message = json.loads(await ws.recv())
        if message.get("op") == "advertise":
            channels.update({c["topic"]: c for c in message["channels"]})
    return ws, info, channels


async def _first_message(ws, channel: dict, subscription: int) -> bytes:
    """Subscribe to `channel`; the payload of its first message."""
    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": subscription, "channelId": channel["id"]}]}))
    while True:
        data = await ws.recv()
        if isinstance(data, bytes) and data[0] == 1:     # messageData: op, subscription id, log time, payload
            if int.from_bytes(data[1:5], "little") == subscription:
                return data[13:]


async def _first_joint_state(port: int, run: subprocess.Popen):
    """(serverInfo, the /joint_states channel, its first message's CDR, the answer to a client advertise)."""
    ws, info, channels = await _connect(port, run)
    async with ws:
        channel = channels["/joint_states"]
        payload = await _first_message(ws, channel, 1)
        # A client that tries to publish into the run is refused.
        await ws.send(json.dumps({"op": "advertise", "channels": [
            {"id": 9, "topic": "/arm/motor_current", "encoding": "cdr", "schemaName": "sensor_msgs/msg/JointState"}]}))
        refusal = None
        while refusal is None:
            answer = await ws.recv()
            if isinstance(answer, str) and json.loads(answer).get("op") == "status":
                refusal = json.loads(answer)
        return info, channel, payload, refusal


def test_foxglove_serves_the_running_stack_read_only(tmp_path):
    pytest.importorskip("foxglove")
    pytest.importorskip("websockets")
    from arm_common import cdr
    port, out = _free_port(), tmp_path / "live"
    env = dict(os.environ)
    env.pop("ROS_DOMAIN_ID", None)
    # A run longer than the test needs (it is stopped once the client has what it asked for): a loaded
    # machine can take seconds to start the bridge, and a run that ended first closed the socket under it.
    run = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "run", "flex2-point", "--set", "duration=120",
                            "--set", "foxglove=true", "--set", f"foxglove_port={port}", "--no-plots",
                            "--out", str(out)], env=env, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True)
    try:
        info, channel, payload, refusal = asyncio.run(asyncio.wait_for(_first_joint_state(port, run), 300))
    finally:
        if run.poll() is None:
            run.send_signal(signal.SIGINT)     # enough seen: stop the run (it closes its bag)
        _, stderr = run.communicate(timeout=120)
    assert info["op"] == "serverInfo" and not set(info["capabilities"]) & {"clientPublish", "parameters", "services"}
    assert (channel["encoding"], channel["schemaName"], channel["schemaEncoding"]) == \
        ("cdr", "sensor_msgs/msg/JointState", "ros2msg")
    state = cdr.joint_state_reader()(bytes(payload))
    assert state.name == ("link1", "link2", "motor1", "motor2")
    assert refusal["level"] == 2 and "clientPublish" in refusal["message"]
    assert run.returncode in (0, 130), stderr
    assert f"ws://127.0.0.1:{port}" in stderr


async def _description_after_a_state(port: int, run: subprocess.Popen) -> bytes:
    """/robot_description subscribed to once a state has come: long after the sim published it."""
    ws, _, channels = await _connect(port, run, needed=("/joint_states", "/robot_description"))
    async with ws:
        await _first_message(ws, channels["/joint_states"], 1)
        return await _first_message(ws, channels["/robot_description"], 2)


def test_a_viewer_that_subscribes_late_gets_the_urdf(tmp_path):
    pytest.importorskip("foxglove")
    pytest.importorskip("websockets")
    from arm_recording.bag_summary import cdr_string
    port, out = _free_port(), tmp_path / "live"
    env = {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}
    run = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "run", "urdf-hold", "--set", "urdf=rrr",
                            "--set", "duration=120", "--set", "foxglove=true", "--set", f"foxglove_port={port}",
                            "--no-plots", "--out", str(out)], env=env, cwd=REPO, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    try:
        payload = asyncio.run(asyncio.wait_for(_description_after_a_state(port, run), 300))
    finally:
        if run.poll() is None:
            run.send_signal(signal.SIGINT)
        _, stderr = run.communicate(timeout=120)
    text = cdr_string(bytes(payload))                # a std_msgs/String: the URDF the sim runs
    assert text.lstrip().startswith("<?xml") or text.lstrip().startswith("<robot"), text[:200]
    assert "<joint" in text and "<link" in text
    assert run.returncode in (0, 130), stderr


def test_the_bridge_refuses_a_port_in_use_naming_it(tmp_path, free_domain):
    from arm_bringup.launcher import find_executable, write_params_file
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        params = tmp_path / "foxglove_bridge.yaml"
        write_params_file(params, "foxglove_bridge", {"host": "127.0.0.1", "port": port})
        env = dict(os.environ, ROS_DOMAIN_ID=str(free_domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        proc = subprocess.run([str(find_executable("arm_bringup", "foxglove_bridge")), "--ros-args",
                               "--params-file", str(params)], env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert f"cannot listen on 127.0.0.1:{port}" in proc.stderr and "Traceback" not in proc.stderr
