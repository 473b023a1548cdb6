"""`arm reindex BAG`: make a recording that was killed (no MCAP summary or footer) complete again.

rosbags and `ros2 bag` need a complete MCAP; mcap_ros2's streaming reader and `arm analyze` read the
truncated file as it is. Reindexing rewrites every message of the readable part (up to the last complete
chunk) into a new, complete file, and a metadata record `arm_reindex` says what was lost, so reports still say
the recording was truncated. The original bytes are never changed:
- a bag directory (its `.mcap` is the one metadata.yaml lists, so a copied or renamed bag works): the new file
  is `<dir>_0.mcap` with a fresh metadata.yaml, and the original is kept beside it as `<file>.truncated`;
- a bare `.mcap` file: the new bag is the directory `<stem>_reindexed/` beside it.
"""
from __future__ import annotations

import shutil
from pathlib import Path

from mcap.records import Channel, Metadata, Schema

from arm_common.errors import EXIT_RECORDING, ArmError, RecordingUnreadable
from arm_recording.bag_reader import _records
from arm_recording.mcap_records import RecordMessage
from arm_recording.recording_path import recording_files
from arm_recording.bag_writer import RESERVE_NAME, BagWriter
from arm_recording.message_definitions import MessageDefinition


def reindex(path: Path) -> tuple[str, Path | None]:
    """Make a truncated recording complete: (the truncation reason, the complete bag), or ('', None) when it
    was complete already. RecordingUnreadable when there is no recording at `path`."""
    path = Path(path)
    mcap = recording_files(path)[0]
    bag_dir = path if path.is_dir() else None
    records, scan, late_error = _records(mcap)
    if scan.complete:
        records.close()
        return "", None
    if bag_dir is not None:   # the writer's disk reserve, left by a killed recorder: room for the new file
        (bag_dir / RESERVE_NAME).unlink(missing_ok=True)
    name = bag_dir.name if bag_dir is not None else f"{mcap.stem}_reindexed"
    staging = mcap.parent / f".{name}.reindex"
    shutil.rmtree(staging, ignore_errors=True)
    try:
        reason = _rewrite(records, scan, late_error, staging / name, mcap.name + ".truncated" if bag_dir else mcap.name)
    except OSError as err:   # no room for the new file (a recording that filled its disk): the original stays
        records.close()
        shutil.rmtree(staging, ignore_errors=True)
        raise ArmError(f"cannot reindex {path}: {err.strerror or err}; the recording is unchanged and readable "
                       f"as it is; free space, then run `arm reindex {path}`", EXIT_RECORDING) from None
    if bag_dir is None:
        target = mcap.parent / name
        if target.exists():
            shutil.rmtree(staging, ignore_errors=True)
            raise RecordingUnreadable(f"{target} exists already: move it away to reindex {mcap} again")
        shutil.move(str(staging / name), str(target))
    else:
        mcap.rename(mcap.with_name(mcap.name + ".truncated"))
        new = staging / name / f"{name}_0.mcap"
        new.rename(bag_dir / new.name)
        shutil.move(str(staging / name / "metadata.yaml"), str(bag_dir / "metadata.yaml"))
        target = bag_dir
    shutil.rmtree(staging, ignore_errors=True)
    return reason, target


def _rewrite(records, scan, late_error, out_dir: Path, original_name: str) -> str:
    """Every readable record into a new complete bag at out_dir; returns the truncation reason (and what of the
    readable part could not be carried over: a channel without its schema, a message without its channel)."""
    schemas, topics = {}, {}
    dropped: dict[str, int] = {}
    with BagWriter(out_dir) as writer:
        for record in records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                topic = _carry_channel(writer, record, schemas.get(record.schema_id))
                if topic is None:
                    dropped[f"channel {record.topic!r} (no usable schema)"] = 1
                else:
                    topics[record.id] = topic
            elif type(record) is RecordMessage:
                if record.channel_id not in topics:
                    key = f"messages of channel {record.channel_id}"
                    dropped[key] = dropped.get(key, 0) + 1
                    continue
                writer.write(topics[record.channel_id], record.data, record.log_time,
                             record.publish_time, record.sequence)
            elif isinstance(record, Metadata) and record.name != "rosbag2":
                writer.add_metadata(record.name, dict(record.metadata))
        reason = late_error() or scan.reason
        if dropped:
            reason += "; not carried over: " + ", ".join(f"{n} {what}" for what, n in dropped.items())
        writer.add_metadata("arm_reindex", {"truncated": reason, "original": original_name})
    return reason


def _carry_channel(writer: BagWriter, channel: Channel, schema: Schema | None) -> str | None:
    """Declare the channel's topic in the new bag; None when it cannot be (its schema is missing or unreadable,
    or the topic is already there with another type)."""
    if schema is None:
        return None
    try:
        definition = MessageDefinition(schema.name, schema.data.decode(), channel.metadata.get("topic_type_hash", ""))
        try:
            writer.add_topic(channel.topic, schema.name, channel.metadata.get("offered_qos_profiles", ""),
                             definition=definition)
        except ValueError:   # QoS text metadata.yaml cannot carry: keep the messages, drop the QoS
            writer.add_topic(channel.topic, schema.name, "", definition=definition)
    except (ValueError, UnicodeDecodeError):
        return None
    return channel.topic
