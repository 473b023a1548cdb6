"""`arm reindex` of a split recording killed mid-file: the incomplete file rewritten under its name (the original
kept), the closed ones untouched, metadata.yaml counting every file; rosbags (the second reader) then reads it
all, and the messages are the killed copy's own, read as it was."""
import hashlib
import shutil

import pytest
import yaml

from arm_recording.bag_reader import read_bag
from known_bags import raw_messages
from arm_recording.reindex import reindex
from known_bags import run_bag

rosbags = pytest.importorskip("rosbags.rosbag2")


def sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture
def killed(tmp_path):
    w = run_bag(tmp_path / "live", close=False, max_bag_duration=0.1)
    shutil.copytree(tmp_path / "live", tmp_path / "killed")
    w.close()
    return tmp_path / "killed"


def test_a_killed_split_bag_is_made_whole_file_by_file(killed):
    closed = {f.name: sha(f) for f in sorted(killed.glob("*.mcap"))[:-1]}
    last = sorted(killed.glob("*.mcap"))[-1]
    before_last = sha(last)
    _, cut_messages, cut_reason = raw_messages(killed)
    reason, target = reindex(killed)
    assert target == killed and reason.startswith(f"{last.name}: ") and cut_reason.startswith(last.name)
    assert {f: sha(killed / f) for f in closed} == closed                     # the closed files as they were
    assert sha(killed / f"{last.name}.truncated") == before_last
    assert raw_messages(killed)[1] == cut_messages                             # every message kept, in order
    bag = read_bag(killed)
    assert bag.metadata_named("arm_reindex")[0]["original"] == f"{last.name}.truncated"
    info = yaml.safe_load((killed / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["relative_file_paths"] == ["live_0.mcap", "live_1.mcap", "live_2.mcap"]
    assert info["message_count"] == len(cut_messages) == sum(f["message_count"] for f in info["files"])
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    assert counts == {topic: sum(1 for _, t, _ in cut_messages if t == topic)
                      for topic in ("/joint_states", "/clock", "/arm/run_description")}
    with rosbags.Reader(killed) as reader:
        assert [(t, bytes(raw)) for _, t, raw in reader.messages()] == [(t, raw) for t, _, raw in cut_messages]
    assert reindex(killed) == ("", None)                                       # whole now: nothing to do
