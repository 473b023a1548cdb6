"""A full disk under the bag writer (a small tmpfs this test mounts; skipped where mounting is not permitted):
the file is cut back to its last complete chunk, and the metadata.yaml `abandon` writes counts exactly the
messages it holds, wherever the disk ran out (a chunk, its message indexes, a metadata record)."""
import pytest
import yaml

pytest.importorskip("mcap")

from arm_common.cdr import encode_joint_state  # noqa: E402
from arm_recording import message_definitions as md  # noqa: E402
from arm_recording.readable_part import scan_mcap  # noqa: E402
from arm_recording.bag_writer import RESERVE_NAME, BagWriter, qos_profiles_yaml  # noqa: E402


pytestmark = pytest.mark.disk_size("400k")


@pytest.mark.parametrize("chunk_size, metadata_every", [(4096, 0), (16384, 0), (65536, 0), (4096, 50)])
def test_a_full_disk_leaves_a_file_cut_at_a_chunk_and_described_exactly(small_disk, count_streamed_messages,
                                                                         chunk_size, metadata_every):
    try:
        writer = BagWriter(small_disk / f"bag{chunk_size}", storage_chunk_size=chunk_size)
        writer.add_topic("/joint_states", "sensor_msgs/msg/JointState", qos_profiles_yaml())
    except md.DefinitionNotFoundError as err:
        pytest.skip(f"no ROS message definitions here: {err}")
    k = 0
    with pytest.raises(OSError) as full:
        while True:   # incompressible values, so the disk fills within a few hundred chunks
            raw = encode_joint_state(k * 1_000_000, ("a", "b"), [k * 1.1e-3, k ** 0.5], [1.0 / (k + 1), k * 7.3])
            writer.write("/joint_states", raw, k, k)
            if metadata_every and k % metadata_every == 0:
                writer.add_metadata("note", {"k": str(k) * 100})
            k += 1
    assert full.value.errno == 28            # ENOSPC
    assert writer.abandon()                  # the reserve makes room for metadata.yaml
    assert not (writer.bag_dir / RESERVE_NAME).exists()
    with open(writer.mcap_path, "rb") as f:
        scan = scan_mcap(f, writer.mcap_path.stat().st_size)
    assert not scan.complete and "at a record boundary" in scan.reason
    meta = yaml.safe_load(writer.metadata_path.read_text())["rosbag2_bagfile_information"]
    held = count_streamed_messages(writer.mcap_path)
    assert 0 < held == meta["message_count"] == meta["topics_with_message_count"][0]["message_count"] <= k
