"""What a user names as a recording (arm_recording.recording_path): a bag directory or a bare .mcap; anything
else is refused in one line (RecordingUnreadable, the `arm` command's exit 2) before anything is read."""
import pytest

from arm_common.errors import EXIT_BAD_INPUT, RecordingUnreadable
from arm_recording.recording_path import MCAP_MAGIC, recording_files
from known_bags import small_chunked_bag

pytest.importorskip("mcap")


def refused(path):
    with pytest.raises(RecordingUnreadable) as err:
        recording_files(path)
    assert err.value.exit_code == EXIT_BAD_INPUT
    return str(err.value)


def test_a_bag_directory_gives_its_files_and_a_bare_file_itself(tmp_path):
    bag = small_chunked_bag(tmp_path).bag_dir
    assert recording_files(bag) == [bag / "bag_0.mcap"]
    assert recording_files(str(bag / "bag_0.mcap")) == [bag / "bag_0.mcap"]
    (bag / "metadata.yaml").unlink()               # without metadata.yaml, its .mcap files by their index
    (bag / "bag_1.mcap").write_bytes((bag / "bag_0.mcap").read_bytes())
    assert recording_files(bag) == [bag / "bag_0.mcap", bag / "bag_1.mcap"]


def test_the_magic_is_mcaps():
    assert MCAP_MAGIC == b"\x89MCAP0\r\n"          # the MCAP specification's opening bytes


def test_what_is_not_a_recording_is_refused_saying_what_it_is(tmp_path):
    assert refused(tmp_path / "nothing") == (f"no recording at {tmp_path / 'nothing'}: give a bag directory or a "
                                             ".mcap file")
    (tmp_path / "empty_dir").mkdir()
    assert refused(tmp_path / "empty_dir") == (f"{tmp_path / 'empty_dir'} holds no .mcap recording: give a bag "
                                               "directory or a .mcap file")
    (tmp_path / "empty.mcap").write_bytes(b"")
    assert refused(tmp_path / "empty.mcap") == (f"{tmp_path / 'empty.mcap'} is empty: a recording is a bag "
                                                "directory or a .mcap file")
    (tmp_path / "notes.txt").write_text("hello")
    assert refused(tmp_path / "notes.txt") == (f"{tmp_path / 'notes.txt'} is not an MCAP file: a recording is a bag "
                                               "directory or a .mcap file")
    (tmp_path / "short.mcap").write_bytes(MCAP_MAGIC[:-1])
    assert "is not an MCAP file" in refused(tmp_path / "short.mcap")


def test_a_bag_whose_files_are_not_mcap_or_whose_metadata_is_damaged_is_refused(tmp_path):
    bag = tmp_path / "run"
    bag.mkdir()
    (bag / "run_0.mcap").write_bytes(b"PK\x03\x04 a zip")
    assert refused(bag) == f"{bag / 'run_0.mcap'} is not an MCAP file: a recording is a bag directory or a .mcap file"
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [not, a, mapping]")
    assert refused(bag) == (f"{bag / 'metadata.yaml'} is not a rosbag2 metadata.yaml: repair it, or move it away to "
                            "read the .mcap files alone")
