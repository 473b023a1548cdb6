"""Recordings with known contents, written with our bag writer, for the tests of the reader, the loader and
the commands that read bags: a flex2-like run whose every value is known (`write_bag`), a small bag of many
chunks (`small_chunked_bag`), and a bag of three standard types whose every field is known, as CDR bytes from
rosbags' serialiser or from an rclpy publisher (`standard_messages`, `write_standard_bag`)."""
import json

import numpy as np
import pytest

from arm_common import run_description as rd
from arm_common.cdr import encode_clock, encode_joint_state, encode_trajectory
from arm_recording import message_definitions as md
from arm_recording.bag_writer import BagWriter
from arm_recording.mcap_file import McapFile
from arm_recording.qos_profiles import qos_profiles_yaml

rosbags_typesys = pytest.importorskip("rosbags.typesys")
STORE = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
JOINTS = ("link1", "link2", "motor1", "motor2")
MOTORS = ("motor1", "motor2")
N = 40
TS_NS = 1_000_000
TOPICS = {"/joint_states": "sensor_msgs/msg/JointState", "/arm/reference": "trajectory_msgs/msg/JointTrajectory",
          "/arm/motor_current": "sensor_msgs/msg/JointState", "/clock": "rosgraph_msgs/msg/Clock",
          "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray", "/arm/controller_design": "std_msgs/msg/String",
          "/arm/drive": "sensor_msgs/msg/JointState"}
RUN_INFO = {"scenario": "flex2-point", "system": "flex2", "window": [0.01, 0.03],
            "settings": {"controller": "pd", "reference": "point", "variant": "published", "k_t": 0.8, "Ts": 0.001},
            "nodes": {"sim": {"Ts": 0.001, "k_t": 0.8}}}
DESIGN = {"gains": "published", "K": [[1.0, 2.0]]}


def _diagnostics(t_ns, name, message, values):
    t = STORE.types
    stamp = t["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
    status = t["diagnostic_msgs/msg/DiagnosticStatus"](
        level=0, name=name, message=message, hardware_id="",
        values=[t["diagnostic_msgs/msg/KeyValue"](key=k, value=v) for k, v in values.items()])
    msg = t["diagnostic_msgs/msg/DiagnosticArray"](header=t["std_msgs/msg/Header"](stamp=stamp, frame_id=""),
                                                   status=[status])
    return bytes(STORE.serialize_cdr(msg, "diagnostic_msgs/msg/DiagnosticArray"))


def _string(text):
    return bytes(STORE.serialize_cdr(STORE.types["std_msgs/msg/String"](data=text), "std_msgs/msg/String"))


def open_bag(bag_dir, topics: dict) -> BagWriter:
    """A bag writer with `topics` ({name: type}) added; the test is skipped where no ROS message definitions are
    installed."""
    try:
        writer = BagWriter(bag_dir, storage_chunk_size=4096)
        for topic, type_name in topics.items():
            writer.add_topic(topic, type_name, qos_profiles_yaml())
    except md.DefinitionNotFoundError as err:
        pytest.skip(f"no ROS message definitions here: {err}")
    return writer


def write_run(writer: BagWriter, scenario: str, system: str, settings: dict, nodes: dict, design: dict,
              window=(0.0, float("inf"))) -> None:
    """The run's description as `arm run` records it (its arm_run record: the scenario's window, default the
    whole run; None: a scenario without one) and its design."""
    info = {"scenario": scenario, "system": system, "settings": settings, "nodes": nodes}
    if window is not None:
        info["window"] = list(window)
    writer.add_metadata("arm_run", {k: json.dumps(v) for k, v in info.items()})
    writer.write("/arm/controller_design", _string(json.dumps(design)), 1, 1)


def expected():
    """The values written: state rows k = 0..N-1; the reference lacks stamp 0; copies of stamp 5 differ."""
    k = np.arange(N)
    pos = np.column_stack([0.01 * k * (j + 1) for j in range(4)])
    return {"t_ns": k * TS_NS, "position": pos, "velocity": 10 * pos, "effort": np.column_stack(
        [np.zeros(N), np.zeros(N), 800.0 + k, 400.0 - k]), "x_ref": np.tile([1.0, 0, 1.5, 0, 1.0, 0, 1.5, 0], (N, 1))}


def write_bag(bag_dir, metadata=True):
    e = expected()
    writer = open_bag(bag_dir, TOPICS)
    log = 10**9
    if metadata:
        writer.add_metadata("arm_run", {key: json.dumps(value) for key, value in RUN_INFO.items()})
    writer.write("/arm/controller_design", _string(json.dumps(DESIGN)), log, log)
    for k in range(N):
        t_ns = int(e["t_ns"][k])
        log += 1000
        writer.write("/clock", encode_clock(t_ns), log, log)
        state = encode_joint_state(t_ns, JOINTS, e["position"][k], e["velocity"][k], e["effort"][k])
        writer.write("/joint_states", state, log, log)
        if k == 5:   # a re-sent state with other values: the first copy is the one the stack used
            writer.write("/joint_states", encode_joint_state(t_ns, JOINTS, -e["position"][k], e["velocity"][k],
                                                             e["effort"][k]), log + 1, log + 1)
        if k > 0:
            x_ref = e["x_ref"][k]
            writer.write("/arm/reference", encode_trajectory(t_ns, JOINTS, x_ref[0::2], x_ref[1::2]), log, log)
        names = [f"current/{m}" for m in MOTORS] + (["watchdog/lqr_pid"] if k == N - 1 else [])
        writer.write("/arm/motor_current", encode_joint_state(t_ns, names, effort=[k, -k] + [1.0] * (k == N - 1)),
                     log, log)
    writer.write("/diagnostics", _diagnostics(log, "sim", "run complete", {"steps": str(N - 1), "stale": "2"}),
                 log, log)
    writer.close()
    return bag_dir


STRING = b"\x00\x01\x00\x00\x02\x00\x00\x00x\x00"   # std_msgs/String "x" as CDR


def small_chunked_bag(tmp_path):
    """500 messages on /a, a topic added mid-run with 299 more, chunks of 2 KiB, an attachment and metadata."""
    writer = BagWriter(tmp_path / "bag", 2048)
    writer.add_topic("/a", "sensor_msgs/msg/JointState", qos_profiles_yaml())
    writer.add_attachment("scenario.yaml", "text/yaml", b"duration: 1")
    for i in range(500):
        writer.write("/a", bytes([i % 256]) * 100, 1000 + i, 2000 + i, sequence=i)
        if i == 200:
            writer.add_topic("/b", "std_msgs/msg/String", qos_profiles_yaml())
        if i > 200:
            writer.write("/b", STRING, 5000 + i, 5000 + i)
    writer.add_metadata("parameters", {"k": "v"})
    writer.close()
    return writer


# -- a bag of three standard types with every field known: the rosbag2 format's test data ------------------------
JOINT_STATE = "sensor_msgs/msg/JointState"
CLOCK = "rosgraph_msgs/msg/Clock"
DIAGNOSTICS = "diagnostic_msgs/msg/DiagnosticArray"
STANDARD_TOPICS = {"/joint_states": JOINT_STATE, "/clock": CLOCK, "/diagnostics": DIAGNOSTICS}
STANDARD_JOINTS = ["link1", "link2", "motor1", "motor2"]
N_STANDARD_STATES = 300
STANDARD_CHUNK = 4096   # small chunks, so that the bag has many
STANDARD_QOS = {
    "/joint_states": qos_profiles_yaml("reliable", "volatile", "keep_last", 100),
    "/clock": qos_profiles_yaml("best_effort", "volatile", "keep_last", 1),
    "/diagnostics": qos_profiles_yaml("reliable", "transient_local", "keep_last", 10),
}
# Minimal copies of the real definitions (same fields, so the same type hashes) for machines without ROS
# message packages.
FAKE_MSGS = {
    "builtin_interfaces/msg/Time": "# seconds and nanoseconds\nint32 sec\nuint32 nanosec\n",
    "std_msgs/msg/Header": "# Standard metadata\n\nbuiltin_interfaces/Time stamp\n\nstring frame_id\n",
    JOINT_STATE: "std_msgs/Header header\n\nstring[] name\nfloat64[] position\n"
                 "float64[] velocity\nfloat64[] effort\n",
    CLOCK: "builtin_interfaces/Time clock\n",
    "diagnostic_msgs/msg/KeyValue": "string key\nstring value\n",
    "diagnostic_msgs/msg/DiagnosticStatus": "# levels\nbyte OK=0\nbyte WARN=1\nbyte ERROR=2\n"
                                            "byte STALE=3\n\nbyte level\nstring name\n"
                                            "string message\nstring hardware_id\nKeyValue[] values\n",
    DIAGNOSTICS: "std_msgs/Header header # for timestamp\nDiagnosticStatus[] status # components\n",
}


def write_fake_prefix(root, msgs: dict):
    """An ament prefix at `root` holding `msgs` (type name -> .msg text), each type's description (its RIHS01
    hash, as rosbags computes it) beside its .msg where the Jazzy type store knows the type."""
    for type_name, text in msgs.items():
        package, _, name = type_name.split("/")
        marker = root / "share" / "ament_index" / "resource_index" / "packages" / package
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.touch()
        msg_dir = root / "share" / package / "msg"
        msg_dir.mkdir(parents=True, exist_ok=True)
        (msg_dir / f"{name}.msg").write_text(text, encoding="utf-8")
        if type_name in STORE.types:
            description = {"type_hashes": [{"type_name": type_name, "hash_string": STORE.hash_rihs01(type_name)}]}
            (msg_dir / f"{name}.json").write_text(json.dumps(description), encoding="utf-8")
    return root


def standard_messages() -> dict:
    """(log_time_ns, fields) per topic: N_STANDARD_STATES states (k = 101 repeats the stamp of k = 100, every
    third has no effort), a clock every 10 and a driver status every 50."""
    out = {topic: [] for topic in STANDARD_TOPICS}
    for k in range(N_STANDARD_STATES):
        stamp_ns = k * 1_000_000 if k != 101 else 100 * 1_000_000
        q = [0.001 * k * (j + 1) for j in range(len(STANDARD_JOINTS))]
        fields = {"stamp_ns": stamp_ns, "name": STANDARD_JOINTS, "position": q,
                  "velocity": [10.0 * v for v in q],
                  "effort": [] if k % 3 == 0 else [0.5 * v for v in q]}   # no effort: what serialize_message pads
        out["/joint_states"].append((1_000_000_000 + k * 1_000_000 + 7, fields))
        if k % 10 == 0:
            out["/clock"].append((1_000_000_000 + k * 1_000_000 + 3, {"stamp_ns": stamp_ns}))
        if k % 50 == 0:
            out["/diagnostics"].append((1_000_000_000 + k * 1_000_000 + 9, {
                "stamp_ns": stamp_ns, "level": 1, "name": "current_driver",
                "message": f"saturated {k}", "values": [("motor1", "2.5"), ("motor2", "-2.5")]}))
    return out


def ros_time(stamp_ns: int) -> tuple[int, int]:
    return divmod(stamp_ns, 1_000_000_000)


def rosbags_bytes(topic: str, f: dict) -> bytes:
    """A standard message as rosbags' CDR serialiser writes it (exact size, no ROS needed)."""
    types = STORE.types
    sec, nsec = ros_time(f["stamp_ns"])
    stamp = types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)
    header = types["std_msgs/msg/Header"](stamp=stamp, frame_id="world")
    if topic == "/joint_states":
        msg = types[JOINT_STATE](header=header, name=f["name"], position=np.array(f["position"], dtype=np.float64),
                                 velocity=np.array(f["velocity"], dtype=np.float64),
                                 effort=np.array(f["effort"], dtype=np.float64))
    elif topic == "/clock":
        msg = types[CLOCK](clock=stamp)
    else:
        kv = types["diagnostic_msgs/msg/KeyValue"]
        status = types["diagnostic_msgs/msg/DiagnosticStatus"](
            level=f["level"], name=f["name"], message=f["message"], hardware_id="",
            values=[kv(key=k, value=v) for k, v in f["values"]])
        msg = types[DIAGNOSTICS](header=header, status=[status])
    return bytes(STORE.serialize_cdr(msg, STANDARD_TOPICS[topic]))


def rclpy_message(topic: str, f: dict):
    """A standard message as an rclpy object."""
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Header
    sec, nsec = ros_time(f["stamp_ns"])
    header = Header(stamp=Time(sec=sec, nanosec=nsec), frame_id="world")
    if topic == "/joint_states":
        return JointState(header=header, name=f["name"], position=f["position"],
                          velocity=f["velocity"], effort=f["effort"])
    if topic == "/clock":
        return Clock(clock=Time(sec=sec, nanosec=nsec))
    return DiagnosticArray(header=header, status=[DiagnosticStatus(
        level=bytes([f["level"]]), name=f["name"], message=f["message"],
        values=[KeyValue(key=k, value=v) for k, v in f["values"]])])


def standard_classes() -> dict:
    from diagnostic_msgs.msg import DiagnosticArray
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    return {"/joint_states": JointState, "/clock": Clock, "/diagnostics": DiagnosticArray}


def write_standard_bag(bag_dir, message_bytes: dict, prefixes, chunk_size: int = STANDARD_CHUNK):
    """The standard messages (`message_bytes`: topic -> [(log_time_ns, CDR, fields)]) in log-time order, as a
    recorder writes them (publish time = log time − 5 ns), with an attachment and a metadata record."""
    with BagWriter(bag_dir, chunk_size, prefixes=prefixes, custom_data={"scenario": "flex2_fixed_point"}) as writer:
        for topic, type_name in STANDARD_TOPICS.items():
            writer.add_topic(topic, type_name, STANDARD_QOS[topic])
        writer.add_attachment("scenario.yaml", "application/yaml", b"controller: lqr_pid\n")
        writer.add_metadata("parameters", {"Ts": "0.001", "mode": "zoh"})
        stream = sorted((log, topic, data) for topic, items in message_bytes.items() for log, data, _ in items)
        for log, topic, data in stream:
            writer.write(topic, data, log, log - 5)
    return bag_dir


def mcap_file(bag_dir):
    return bag_dir / f"{bag_dir.name}_0.mcap"


def check_standard_fields(topic: str, msg, f: dict, time_of=lambda t: (t.sec, t.nanosec)) -> None:
    """A decoded standard message (any reader's object) carries the fields `f`."""
    if topic == "/clock":
        assert time_of(msg.clock) == ros_time(f["stamp_ns"])
        return
    assert time_of(msg.header.stamp) == ros_time(f["stamp_ns"])
    assert msg.header.frame_id == "world"
    if topic == "/joint_states":
        assert list(msg.name) == f["name"]
        for key in ("position", "velocity", "effort"):
            np.testing.assert_array_equal(np.asarray(getattr(msg, key), dtype=float), f[key])
    else:
        (status,) = msg.status
        level = status.level
        assert (level[0] if isinstance(level, (bytes, bytearray)) else int(level)) == f["level"]
        assert (status.name, status.message) == (f["name"], f["message"])
        assert [(kv.key, kv.value) for kv in status.values] == f["values"]


# -- damaged copies, for the fuzz tests ---------------------------------------------------------------------------
MCAP_MAGIC = b"\x89MCAP0\r\n"


def flip(data: bytes, bits) -> bytes:
    """`data` with the given bits flipped (bit b is bit b % 8 of byte b // 8)."""
    out = bytearray(data)
    for bit in bits:
        out[bit // 8] ^= 1 << (bit % 8)
    return bytes(out)


def damaged(data: bytes, with_magic: bool = False):
    """A hypothesis strategy of bytes made from `data`: cut short, with up to 8 bits flipped, both, or random
    (after MCAP's magic when `with_magic`)."""
    from hypothesis import strategies as st
    bits = st.lists(st.integers(0, 8 * len(data) - 1), min_size=1, max_size=8)
    cut = st.integers(0, len(data)).map(lambda n: data[:n])
    flipped = bits.map(lambda b: flip(data, b))
    both = st.tuples(bits, st.integers(0, len(data))).map(lambda a: flip(data, a[0])[:a[1]])
    noise = st.binary(max_size=2 * len(data)).map(lambda b: (MCAP_MAGIC + b) if with_magic else b)
    return st.one_of(cut, flipped, both, noise)


def fuzz_profile():
    """The fuzz tests' hypothesis settings: the CI profile (a few hundred examples in all, well under a minute), or
    `ARM_FUZZ_PROFILE=thorough` for many more. Every example has a deadline, so a hang fails too."""
    import os
    from hypothesis import HealthCheck, settings
    settings.register_profile("ci", max_examples=40, deadline=5000, database=None, derandomize=True,
                              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    settings.register_profile("thorough", max_examples=1000, deadline=20000, database=None,
                              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    return settings.get_profile(os.environ.get("ARM_FUZZ_PROFILE", "ci"))


@pytest.fixture(scope="module", name="bag")
def written_bag(tmp_path_factory):
    """Fixture `bag`: the bag of known contents (write_bag), written once a module, that the fuzz tests damage."""
    return write_bag(tmp_path_factory.mktemp("fuzz") / "run")


@pytest.fixture(scope="module", name="mcap_bytes")
def written_mcap_bytes(bag):
    """Fixture `mcap_bytes`: the bytes of that bag's MCAP file."""
    return next(bag.glob("*.mcap")).read_bytes()


def a_bag_of(tmp, source, data: bytes):
    """A copy of the bag directory `source` in `tmp` whose .mcap holds `data`."""
    import shutil
    copy = tmp / source.name
    shutil.copytree(source, copy)
    next(copy.glob("*.mcap")).write_bytes(data)
    return copy


# -- a run's bag with every message known: states 1 ms apart, a clock, the run's description ---------------------
T0 = 1_700_000_000_000_000_000


def string_cdr(text: str) -> bytes:
    """A std_msgs/String's CDR bytes (little-endian)."""
    raw = text.encode() + b"\0"
    return b"\x00\x01\x00\x00" + len(raw).to_bytes(4, "little") + raw


def run_bag(folder, close=True, **limits):
    """300 states 1 ms apart (stamps 0.5 s + k ms, log times T0 + k ms), /clock every 10th, a description."""
    w = BagWriter(folder, 1024, **limits)
    w.add_topic("/joint_states", "sensor_msgs/msg/JointState", qos_profiles_yaml("reliable", "volatile",
                                                                               "keep_last", 100))
    w.add_topic("/clock", "rosgraph_msgs/msg/Clock", qos_profiles_yaml())
    w.add_topic(rd.TOPIC, rd.TYPE, qos_profiles_yaml())
    w.add_metadata("arm_run", {"system": json.dumps("flex2"), "scenario": json.dumps("flex2-point"),
                               "overrides": json.dumps({"controller": "pd"}), "window": json.dumps([15, 20])})
    sim = {"system": "flex2", "scenario": "flex2-point", "run_settings": "{}", "window": [0.5, 0.6]}
    w.write(rd.TOPIC, string_cdr(rd.message("sim", sim, ())), T0, T0)
    for k in range(300):
        w.write("/joint_states", encode_joint_state(500_000_000 + k * 1_000_000, ("q",), [0.1 * k]),
                T0 + k * 1_000_000, 0)
        if k % 10 == 0:
            w.write("/clock", encode_clock(k * 1_000_000), T0 + k * 1_000_000, 0)
    if close:
        w.close()
    return w


# -- a long flex2-like run: minutes of simulated time, random states, for the stretch-by-stretch analysis ------
LONG_RUN_INFO = {"scenario": "flex2-point", "system": "flex2", "window": [15.0, 130.0],
                 "settings": {"controller": "pd", "reference": "point", "variant": "published", "k_t": 0.6,
                              "Ts": 0.2, "duration": 150.0}}


def write_long_flex2_bag(bag_dir, n=751, ts_ns=200_000_000, seed=3, drive=False, loop=False, window=True):
    """n steps ts_ns apart (150 s at 0.2 s), random states and references; step 400 (80 s) re-sent with other
    values 2 s of simulated time later, as a late copy; with `drive`, random /arm/drive series (the driver's
    answer to every state, the final one's too) in mode=electrical with a 60 A limit; with `loop`, random
    /arm/loop_timing series (latencies in [0, 2 ms], some lost); without `window`, a description without one;
    returns (bag_dir, x (n, 8), x_ref (n, 8), effort)."""
    from arm_motor_drive.electrical import PERIOD_QUANTITIES
    rng = np.random.default_rng(seed)
    x, x_ref, effort = rng.normal(size=(n, 8)), rng.normal(size=(n, 8)), rng.normal(size=(n, 2)) * 100
    drive_names = [f"{q}/{m}" for q in PERIOD_QUANTITIES for m in MOTORS]
    series = {"/arm/drive": (drive_names, rng.normal(size=(n, len(drive_names))) * 50) if drive else None,
              "/arm/loop_timing": (("latency_s", "tick_late_s", "period_s", "held"),
                                   _loop_values(rng, n)) if loop else None}
    info = LONG_RUN_INFO if not drive else {**LONG_RUN_INFO, "settings": {**LONG_RUN_INFO["settings"],
                                                                        "mode": "electrical", "current_limit": 60.0}}
    if not window:
        info = {k: v for k, v in info.items() if k != "window"}
    writer = BagWriter(bag_dir, storage_chunk_size=4096)
    for topic in ("/joint_states", "/arm/reference", "/clock", "/diagnostics", *(t for t in series if series[t])):
        writer.add_topic(topic, TOPICS.get(topic, "sensor_msgs/msg/JointState"), qos_profiles_yaml())
    writer.add_metadata("arm_run", {key: json.dumps(value) for key, value in info.items()})
    log = 10**9
    for k in range(n):
        t_ns, log = k * ts_ns, log + 1000
        writer.write("/clock", encode_clock(t_ns), log, log)
        writer.write("/joint_states", encode_joint_state(t_ns, JOINTS, x[k, 0::2], x[k, 1::2],
                                                         [0.0, 0.0, *effort[k]]), log, log)
        writer.write("/arm/reference", encode_trajectory(t_ns, JOINTS, x_ref[k, 0::2], x_ref[k, 1::2]), log, log)
        for topic, named in series.items():
            if named:
                writer.write(topic, encode_joint_state(t_ns, named[0], effort=named[1][k]), log, log)
        if k == 410:
            writer.write("/joint_states", encode_joint_state(400 * ts_ns, JOINTS, -x[400, 0::2], x[400, 1::2],
                                                             [0.0, 0.0, *effort[400]]), log, log)
    writer.write("/diagnostics", _diagnostics(log, "sim", "run complete", {"steps": str(n - 1)}), log, log)
    writer.close()
    return bag_dir, x, x_ref, effort


def _loop_values(rng, n):
    """latency_s (NaN: lost), tick_late_s, period_s (NaN at the first step), held, for n steps."""
    latency = rng.uniform(0, 2e-3, n)
    latency[rng.random(n) < 0.05] = np.nan
    period = 0.2 + rng.normal(0, 1e-4, n)
    period[0] = np.nan
    return np.column_stack([latency, rng.uniform(0, 5e-4, n), period, np.isnan(latency).astype(float)])


# -- hand-made MCAP files, record by record ---------------------------------------------------------------------
STRING_DEF = b"string data\n"


def string(text: str) -> bytes:
    raw = text.encode() + b"\x00"
    return b"\x00\x01\x00\x00" + len(raw).to_bytes(4, "little") + raw


def hand_made(path, build, finish=True):
    """An MCAP file from our writer's calls, in the order `build(writer)` makes them."""
    with open(path, "wb") as f:
        writer = McapFile(f, 1 << 20)
        writer.start("ros2", "test")
        build(writer)
        writer.finish() if finish else writer.flush()
    return path


def raw_messages(path) -> tuple[dict, list[tuple[int, str, bytes]], str]:
    """(topics, every (log_time_ns, topic, CDR bytes) in log-time order, truncation reason or "") of a recording,
    as the one reader streams it: what a test compares a recording with."""
    from arm_recording.bag_stream import BagStream
    stream = BagStream(path)
    out = list(stream)
    return dict(stream.topics_seen), out, stream.truncation_reason
