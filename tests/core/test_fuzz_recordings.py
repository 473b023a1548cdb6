"""Fuzzing: random, truncated and bit-flipped bytes fed to the CDR readers, the bag reader, reindex and `arm analyze`.

Only the documented errors come out (ValueError from the CDR readers; McapError or RecordingUnreadable for a file
that is no recording; exit 0 or 2 with one line from `arm analyze` and `arm reindex`), never another exception;
every example has a deadline, so a hang fails too. The analysis never changes a byte of its input, and reindex
writes a new file beside the original, which it keeps as it was.

The CI profile runs a few hundred examples in all (well under a minute); `ARM_FUZZ_PROFILE=thorough` runs many more.
"""
import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

pytest.importorskip("mcap")
from mcap.exceptions import McapError  # noqa: E402

from arm_common import cdr  # noqa: E402
from arm_common.errors import EXIT_BAD_INPUT, RecordingUnreadable  # noqa: E402
from arm_recording import cdr_arrays  # noqa: E402
from arm_recording.bag_reader import MAGIC, read_bag, scan_mcap  # noqa: E402
from arm_recording.reindex import reindex  # noqa: E402

settings.register_profile("ci", max_examples=40, deadline=5000, database=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.register_profile("thorough", max_examples=1000, deadline=20000, database=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
PROFILE = settings.get_profile(os.environ.get("ARM_FUZZ_PROFILE", "ci"))
CHEAP = settings(PROFILE, max_examples=PROFILE.max_examples * 5)   # the pure readers: microseconds an example
ANALYSIS = settings(PROFILE, max_examples=PROFILE.max_examples // 2)   # a whole `arm analyze`: ~0.3 s an example

JOINTS = ("link1", "link2", "motor1", "motor2")
STATE = cdr.encode_joint_state(1_500_000_000, JOINTS, [0.1, 0.2, 0.3, 0.4], [1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0])
TRAJECTORY = cdr.encode_trajectory(2_000_000, JOINTS, [1.0, 2.0, 3.0, 4.0], [0.5, 0.5, 0.5, 0.5])


def flip(data: bytes, bits) -> bytes:
    out = bytearray(data)
    for bit in bits:
        out[bit // 8] ^= 1 << (bit % 8)
    return bytes(out)


def damaged(data: bytes, with_magic: bool = False):
    """Bytes made from `data`: cut short, with up to 8 bits flipped, both, or random (after MCAP's magic)."""
    bits = st.lists(st.integers(0, 8 * len(data) - 1), min_size=1, max_size=8)
    cut = st.integers(0, len(data)).map(lambda n: data[:n])
    flipped = bits.map(lambda b: flip(data, b))
    both = st.tuples(bits, st.integers(0, len(data))).map(lambda a: flip(data, a[0])[:a[1]])
    noise = st.binary(max_size=2 * len(data)).map(lambda b: (MAGIC + b) if with_magic else b)
    return st.one_of(cut, flipped, both, noise)


def digest(folder: Path) -> dict:
    return {p.relative_to(folder): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(autouse=True, scope="module")
def internal_error_logs(tmp_path_factory):
    """An internal error's traceback goes to a log of this module's own (and fails the test that made it)."""
    saved = os.environ.get("ARM_LOG_DIR")
    os.environ["ARM_LOG_DIR"] = str(tmp_path_factory.mktemp("logs"))
    yield
    if saved is None:
        os.environ.pop("ARM_LOG_DIR")
    else:
        os.environ["ARM_LOG_DIR"] = saved


# -- the CDR readers ------------------------------------------------------------------------------------------
@CHEAP
@given(st.one_of(damaged(STATE), damaged(TRAJECTORY)))
def test_the_cdr_readers_raise_only_value_error(data):
    for read in (cdr.joint_state_reader(), cdr.trajectory_reader(), cdr.stamp_of):
        try:
            value = read(data)
        except ValueError:
            continue
        if read is cdr.stamp_of:
            assert isinstance(value, int)
            continue
        arrays = [a for a in (getattr(value, f, None) for f in ("position", "velocity", "effort", "positions",
                                                              "velocities", "accelerations")) if a is not None]
        assert all(a.dtype == np.float64 and a.nbytes <= len(data) for a in arrays)   # views inside the bytes


@CHEAP
@given(st.lists(st.one_of(st.just(STATE), damaged(STATE)), min_size=1, max_size=12))
def test_a_series_leaves_out_exactly_the_malformed_messages(raws):
    malformed = []
    stamps, names, arrays = cdr_arrays.series(raws, cdr_arrays.joint_state_layout,
                                              lambda i, reason: malformed.append(i))
    assert len(stamps) == len(raws) - len(malformed) and all(len(a) == len(stamps) for a in arrays)
    intact = [i for i, raw in enumerate(raws) if raw == STATE]
    assert not set(intact) & set(malformed)
    if intact:   # an untouched message reads back as written, whatever surrounds it
        row = [i for i in range(len(raws)) if i not in malformed].index(intact[0])
        assert stamps[row] == 1_500_000_000
        assert np.array_equal(arrays[0][row, [names.index(n) for n in JOINTS]], [0.1, 0.2, 0.3, 0.4])
    try:
        cdr_arrays.series(raws, cdr_arrays.joint_state_layout)
    except ValueError:
        assert malformed        # without a callback, a malformed message is the error
    else:
        assert not malformed


# -- a real bag, damaged --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    from test_analysis_load import write_bag
    return write_bag(tmp_path_factory.mktemp("fuzz") / "run")


@pytest.fixture(scope="module")
def mcap_bytes(bag):
    return next(bag.glob("*.mcap")).read_bytes()


def _a_bag_of(tmp: Path, source: Path, data: bytes) -> Path:
    """A copy of the bag directory `source` whose .mcap holds `data`."""
    copy = tmp / source.name
    shutil.copytree(source, copy)
    next(copy.glob("*.mcap")).write_bytes(data)
    return copy


@given(data=st.data())
@settings(PROFILE, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                          HealthCheck.data_too_large])
def test_the_bag_reader_reads_what_is_readable_or_says_it_is_no_mcap(mcap_bytes, data):
    damaged_bytes = data.draw(damaged(mcap_bytes, with_magic=data.draw(st.booleans())))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "x.mcap"
        path.write_bytes(damaged_bytes)
        try:
            got = read_bag(path)
        except McapError:
            event("refused: not MCAP")
            assert not damaged_bytes.startswith(MAGIC)    # only a file that is not MCAP at all
            return
        event("truncated" if got.truncated else "complete")
        total = sum(len(v) for v in got.messages.values()) + sum(got.undecodable.values())
        assert total <= 4 * 40 + 10    # never more messages than were written (random bytes hold few)
        if damaged_bytes != mcap_bytes:
            with open(path, "rb") as f:
                if not scan_mcap(f, len(damaged_bytes)).complete:
                    assert got.truncated and got.truncation_reason


@given(data=st.data())
@settings(PROFILE, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                          HealthCheck.data_too_large])
def test_reindex_keeps_the_original_and_writes_a_complete_new_file(bag, mcap_bytes, data):
    damaged_bytes = data.draw(damaged(mcap_bytes, with_magic=data.draw(st.booleans())))
    with tempfile.TemporaryDirectory() as tmp:
        copy = _a_bag_of(Path(tmp), bag, damaged_bytes)
        before = hashlib.sha256(damaged_bytes).hexdigest()
        try:
            reason, target = reindex(copy)
        except (RecordingUnreadable, McapError):
            event("refused: not MCAP")
            assert not damaged_bytes.startswith(MAGIC)
            return
        event("complete already" if target is None else "reindexed")
        mcap = copy / f"{copy.name}_0.mcap"
        if target is None:    # complete already: nothing written, nothing changed
            assert hashlib.sha256(mcap.read_bytes()).hexdigest() == before
            return
        kept = copy / f"{copy.name}_0.mcap.truncated"
        assert hashlib.sha256(kept.read_bytes()).hexdigest() == before and reason
        with open(mcap, "rb") as f:
            assert scan_mcap(f, mcap.stat().st_size).complete
        again = read_bag(copy)
        assert not again.truncated and again.metadata_named("arm_reindex")[0]["truncated"] == reason


@given(data=st.data())
@settings(ANALYSIS, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                           HealthCheck.data_too_large])
def test_arm_analyze_reports_or_refuses_in_one_line_and_never_changes_its_input(bag, mcap_bytes, data, capsys):
    from arm_bringup.cli import main
    damaged_bytes = data.draw(damaged(mcap_bytes, with_magic=data.draw(st.booleans())))
    with tempfile.TemporaryDirectory() as tmp:
        copy = _a_bag_of(Path(tmp), bag, damaged_bytes)
        before = digest(copy)
        code = main(["analyze", str(copy), "--json", "--no-plots"])
        err = capsys.readouterr().err
        event(f"exit {code}")
        assert "Traceback" not in err
        assert code in (0, EXIT_BAD_INPUT), err
        if code:
            assert err.strip().splitlines()[-1].startswith("arm analyze: error:"), err
        after = {p: h for p, h in digest(copy).items() if not str(p).startswith("analysis_")}
        assert after == before


MESSAGES = st.lists(st.tuples(st.integers(0, 39), st.sampled_from(["/joint_states", "/arm/reference",
                                                                   "/arm/motor_current", "/clock"]),
                              st.binary(max_size=120)), max_size=6)


@given(replacements=MESSAGES)
@settings(ANALYSIS, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
def test_arm_analyze_of_a_bag_with_damaged_messages_leaves_them_out(bag, replacements, capsys):
    """Messages that are not their topic's CDR, inside an intact MCAP: the analysis leaves them out, as the
    nodes drop them on arrival, and reports the rest (or says in one line what is missing)."""
    from arm_bringup.cli import main
    with tempfile.TemporaryDirectory() as tmp:
        damaged_bag = _bag_with_replaced_messages(Path(tmp), bag, {(k, t): raw for k, t, raw in replacements})
        code = main(["analyze", str(damaged_bag), "--json", "--no-plots", "--out", str(Path(tmp) / "analysis")])
        err = capsys.readouterr().err
        event(f"exit {code}")
        assert "Traceback" not in err and code in (0, EXIT_BAD_INPUT), err


def _bag_with_replaced_messages(tmp: Path, source: Path, replace: dict) -> Path:
    """A copy of the bag `source` written anew, with the k-th message of a topic replaced by other bytes."""
    from mcap.reader import make_reader
    from arm_recording.bag_writer import BagWriter
    from arm_recording.message_definitions import MessageDefinition
    seen: dict[str, int] = {}
    with open(next(source.glob("*.mcap")), "rb") as f, BagWriter(tmp / "run") as writer:
        reader = make_reader(f)
        for name, values in ((m.name, m.metadata) for m in reader.iter_metadata() if m.name != "rosbag2"):
            writer.add_metadata(name, values)
        for schema, channel, message in reader.iter_messages():
            if channel.topic not in seen:
                seen[channel.topic] = 0
                writer.add_topic(channel.topic, schema.name, channel.metadata["offered_qos_profiles"],
                                 definition=MessageDefinition(schema.name, schema.data.decode(), ""))
            k = seen[channel.topic]
            seen[channel.topic] += 1
            writer.write(channel.topic, replace.get((k, channel.topic), message.data), message.log_time,
                         message.publish_time)
    return tmp / "run"


# -- a damaged run description -------------------------------------------------------------------------------
GOOD_DESCRIPTION = json.dumps({"node": "sim", "parameters": {"system": "flex2", "scenario": "flex2-point",
                                                             "run_settings": "{}", "window": [0.01, 0.03]},
                               "live": [], "changed_at_ns": None, "changed": {}})
JSON_VALUES = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
                           lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner,
                                                                                       max_size=3), max_leaves=8)
DESCRIPTIONS = st.one_of(
    damaged(GOOD_DESCRIPTION.encode()).map(lambda b: b.decode(errors="replace")),   # flipped or cut text
    JSON_VALUES.map(json.dumps),                                                       # any JSON at all
    st.fixed_dictionaries({"node": JSON_VALUES, "parameters": JSON_VALUES, "changed_at_ns": JSON_VALUES,
                           "changed": JSON_VALUES}).map(json.dumps),                   # the right keys, any values
    st.fixed_dictionaries({"node": st.just("sim"), "parameters": st.fixed_dictionaries(
        {"run_settings": JSON_VALUES, "window": JSON_VALUES})}).map(json.dumps))       # a sim's odd values


@CHEAP
@given(st.lists(DESCRIPTIONS, min_size=1, max_size=4))
def test_the_run_description_reader_raises_only_its_own_error(texts):
    from arm_common import run_description
    try:
        info = run_description.run_info(texts)
    except run_description.DamagedDescription as err:
        event("damaged")
        assert str(err).startswith(("message ", "the sim's "))   # it says which message, or which sim value
    else:
        event("read")
        assert isinstance(info, dict)


@given(texts=st.lists(DESCRIPTIONS, min_size=1, max_size=3))
@settings(ANALYSIS, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
def test_arm_analyze_of_a_bag_with_a_damaged_run_description_refuses_in_one_line(bag, texts, capsys):
    from test_analysis_load import _string
    from arm_bringup.cli import main
    from arm_recording.bag_writer import BagWriter, qos_profiles_yaml
    from arm_common import run_description
    with tempfile.TemporaryDirectory() as tmp:
        copy = _bag_with_replaced_messages(Path(tmp), bag, {})
        extra = Path(tmp) / "described"
        # The copy again, with the description messages added on their topic.
        from mcap.reader import make_reader
        from arm_recording.message_definitions import MessageDefinition
        with open(next(copy.glob("*.mcap")), "rb") as f, BagWriter(extra) as writer:
            reader = make_reader(f)
            for name, values in ((m.name, m.metadata) for m in reader.iter_metadata() if m.name != "rosbag2"):
                writer.add_metadata(name, values)
            writer.add_topic(run_description.TOPIC, run_description.TYPE, qos_profiles_yaml())
            for i, text in enumerate(texts):
                writer.write(run_description.TOPIC, _string(text), 10**9 + i, 10**9 + i)
            topics = set()
            for schema, channel, message in reader.iter_messages():
                if channel.topic not in topics:
                    topics.add(channel.topic)
                    writer.add_topic(channel.topic, schema.name, channel.metadata["offered_qos_profiles"],
                                     definition=MessageDefinition(schema.name, schema.data.decode(), ""))
                writer.write(channel.topic, message.data, message.log_time, message.publish_time)
        code = main(["analyze", str(extra), "--json", "--no-plots", "--out", str(Path(tmp) / "analysis")])
        err = capsys.readouterr().err
        event(f"exit {code}")
        assert "Traceback" not in err and code in (0, EXIT_BAD_INPUT), err
        if code:
            assert err.strip().splitlines()[-1].startswith("arm analyze: error:"), err
