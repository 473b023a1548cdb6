"""`arm reindex BAG`: make a recording that was killed (no MCAP summary or footer) complete again.

rosbags and `ros2 bag` need a complete MCAP; mcap_ros2's streaming reader and `arm analyze` read the
truncated file as it is. Reindexing rewrites every message of the readable part (up to the last complete
chunk) into a new, complete `<bag>_0.mcap` with a fresh metadata.yaml; the original is kept beside it as
`<bag>_0.mcap.truncated`, and a metadata record `arm_reindex` says what was lost, so reports still say the
recording was truncated.
"""
from __future__ import annotations

import shutil
from pathlib import Path

from mcap.records import Channel, Message, Metadata, Schema

from arm_recording.bag_reader import _records
from arm_recording.bag_writer import BagWriter
from arm_recording.message_definitions import MessageDefinition


def reindex(bag_dir: Path) -> str:
    """Rewrite a truncated bag in place; returns the truncation reason ('' when it was complete)."""
    bag_dir = Path(bag_dir)
    mcap = bag_dir / f"{bag_dir.name}_0.mcap"
    records, scan, late_error = _records(mcap)
    if scan.complete:
        records.close()
        return ""
    original = mcap.with_name(mcap.name + ".truncated")
    staging = bag_dir.parent / f".{bag_dir.name}.reindex"
    shutil.rmtree(staging, ignore_errors=True)
    schemas, channels = {}, {}
    with BagWriter(staging / bag_dir.name) as writer:
        for record in records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
                schema = schemas[record.schema_id]
                writer.add_topic(record.topic, schema.name, record.metadata.get("offered_qos_profiles", ""),
                                 definition=MessageDefinition(schema.name, schema.data.decode(),
                                                              record.metadata.get("topic_type_hash", "")))
            elif isinstance(record, Message):
                writer.write(channels[record.channel_id].topic, bytes(record.data), record.log_time,
                             record.publish_time, record.sequence)
            elif isinstance(record, Metadata) and record.name != "rosbag2":
                writer.add_metadata(record.name, dict(record.metadata))
        reason = late_error() or scan.reason
        writer.add_metadata("arm_reindex", {"truncated": reason, "original": original.name})
    mcap.rename(original)
    (staging / bag_dir.name / mcap.name).rename(mcap)
    shutil.move(str(staging / bag_dir.name / "metadata.yaml"), str(bag_dir / "metadata.yaml"))
    shutil.rmtree(staging, ignore_errors=True)
    return reason
