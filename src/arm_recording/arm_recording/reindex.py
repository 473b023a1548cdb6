"""`arm reindex BAG`: make a recording that was killed (no MCAP summary or footer) complete again.

rosbags and `ros2 bag` need a complete MCAP; mcap_ros2's streaming reader and `arm analyze` read the
truncated file as it is. Reindexing rewrites every message of the readable part (up to the last complete
chunk) into a new, complete file, and a metadata record `arm_reindex` says what was lost, so reports still say
the recording was truncated. The original bytes are never changed:
- a bag directory (its `.mcap` is the one metadata.yaml lists, so a copied or renamed bag works): the new file
  is `<dir>_0.mcap` with a fresh metadata.yaml, and the original is kept beside it as `<file>.truncated`;
- a bag directory of several files (a split recording): each incomplete file (a kill leaves only the last one
  so) is rewritten under its own name, the original kept beside it as `<file>.truncated`, and metadata.yaml is
  written again from what every file holds (`arm_recording.bag_summary`);
- a bare `.mcap` file: the new bag is the directory `<stem>_reindexed/` beside it.
"""
from __future__ import annotations

import shutil
from pathlib import Path

from mcap.records import Channel, Metadata, Schema

from arm_common.errors import EXIT_RECORDING, ArmError, RecordingUnreadable
from arm_recording import metadata_yaml
from arm_recording.bag_stream import bag_information
from arm_recording.bag_summary import Span, summarize
from arm_recording.qos_profiles import parse_offered_qos
from arm_recording.readable_part import readable_records
from arm_recording.mcap_records import RecordMessage
from arm_recording.recording_path import recording_files
from arm_recording.bag_writer import RESERVE_NAME, BagWriter
from arm_recording.message_definitions import MessageDefinition


def reindex(path: Path) -> tuple[str, Path | None]:
    """Make a truncated recording complete: (the truncation reason, the complete bag), or ('', None) when it
    was complete already. RecordingUnreadable when there is no recording at `path`."""
    path = Path(path)
    files = recording_files(path)
    if path.is_dir() and len(files) > 1:
        return _reindex_split(path, files)
    mcap = files[0]
    bag_dir = path if path.is_dir() else None
    records, scan, late_error = readable_records(mcap)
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
    try:
        return reason, _put_in_place(staging / name, mcap, bag_dir)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _reindex_split(bag_dir: Path, files: list[Path]) -> tuple[str, Path | None]:
    """A split bag: its incomplete files rewritten in place (module docstring), then its metadata.yaml."""
    reasons = []
    for mcap in files:
        records, scan, late_error = readable_records(mcap)
        if scan.complete:
            records.close()
            continue
        (bag_dir / RESERVE_NAME).unlink(missing_ok=True)
        staging = bag_dir / f".{mcap.stem}.reindex"
        shutil.rmtree(staging, ignore_errors=True)
        try:
            reasons.append(f"{mcap.name}: " + _rewrite(records, scan, late_error, staging / mcap.stem,
                                                       mcap.name + ".truncated"))
            mcap.rename(mcap.with_name(mcap.name + ".truncated"))
            (staging / mcap.stem / f"{mcap.stem}_0.mcap").rename(mcap)
        except OSError as err:
            raise ArmError(f"cannot reindex {mcap}: {err.strerror or err}; free space, then run "
                           f"`arm reindex {bag_dir}`", EXIT_RECORDING) from None
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    if not reasons:
        return "", None
    metadata_yaml.write_file(bag_dir / "metadata.yaml", described(bag_dir))
    return "; ".join(reasons), bag_dir


def described(bag_dir: Path) -> dict:
    """The ``rosbag2_bagfile_information`` of a bag directory from what its files hold (its custom_data kept)."""
    summary = summarize(bag_dir)
    old = bag_information(bag_dir / "metadata.yaml") or {}
    topics = [(metadata_yaml.topic_metadata(name, t.type, parse_offered_qos(t.offered_qos_profiles),
                                            summary.hashes.get(name, "")), summary.spans.get(name, Span()).count)
              for name, t in summary.topics.items()]
    files = [(f.path.name, f.span.first_ns, f.span.last_ns, f.span.count) for f in summary.files]
    return metadata_yaml.bagfile_information(files, topics, summary.whole.first_ns, summary.whole.last_ns,
                                             old.get("custom_data") or {}, old.get("ros_distro") or
                                             metadata_yaml.ROS_DISTRO)


def _put_in_place(new_bag: Path, mcap: Path, bag_dir: Path | None) -> Path:
    """Move the new bag where it belongs and return it: into the bag directory (the original renamed
    `<file>.truncated` beside it), or beside the bare file as a directory of its own."""
    if bag_dir is None:
        target = mcap.parent / new_bag.name
        if target.exists():
            raise RecordingUnreadable(f"{target} exists already: move it away to reindex {mcap} again")
        shutil.move(str(new_bag), str(target))
        return target
    mcap.rename(mcap.with_name(mcap.name + ".truncated"))
    new = new_bag / f"{new_bag.name}_0.mcap"
    new.rename(bag_dir / new.name)
    shutil.move(str(new_bag / "metadata.yaml"), str(bag_dir / "metadata.yaml"))
    return bag_dir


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
