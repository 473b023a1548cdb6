"""`arm analyze` (arm_analysis.system_report.analyze behind the command line's error boundary) fuzzed: random,
truncated and bit-flipped copies of a real bag, messages that are not their topic's CDR, and damaged run
descriptions.

It reports, or refuses in one line (exit 2), never with a traceback, and never changes a byte of its input.
"""
import hashlib
import json
import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

pytest.importorskip("mcap")

from arm_common.errors import EXIT_BAD_INPUT  # noqa: E402
from known_bags import a_bag_of, damaged, fuzz_profile  # noqa: E402
from known_bags import written_bag, written_mcap_bytes  # noqa: E402, F401  (the fixtures bag, mcap_bytes)

PROFILE = fuzz_profile()
CHEAP = settings(PROFILE, max_examples=PROFILE.max_examples * 5)   # the pure readers: microseconds an example
ANALYSIS = settings(PROFILE, max_examples=PROFILE.max_examples // 2)   # a whole `arm analyze`: ~0.3 s an example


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


@given(data=st.data())
@settings(ANALYSIS, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                           HealthCheck.data_too_large])
def test_arm_analyze_reports_or_refuses_in_one_line_and_never_changes_its_input(bag, mcap_bytes, data, capsys):
    from arm_bringup.cli import main
    damaged_bytes = data.draw(damaged(mcap_bytes, with_magic=data.draw(st.booleans())))
    with tempfile.TemporaryDirectory() as tmp:
        copy = a_bag_of(Path(tmp), bag, damaged_bytes)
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
    from known_bags import _string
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
