"""The readable part of an MCAP file (arm_recording.readable_part): where it ends and why, read by the records'
headers as the MCAP specification lays them out, and its records, as mcap_records reads them."""
import io
import struct

import pytest

pytest.importorskip("mcap")
from mcap.exceptions import McapError  # noqa: E402

from arm_recording.mcap_records import MalformedMcap, records  # noqa: E402
from arm_recording.readable_part import MAGIC, Bounded, Scan, readable_records, scan_mcap  # noqa: E402
from known_bags import MCAP_MAGIC, small_chunked_bag  # noqa: E402


def heads(data: bytes):
    """(opcode, offset, end) of each top-level record after the magic, by the specification."""
    out, at = [], len(MCAP_MAGIC)
    while at < len(data) - len(MCAP_MAGIC):
        opcode, length = struct.unpack_from("<BQ", data, at)
        out.append((opcode, at, at + 9 + length))
        at += 9 + length
    return out


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return small_chunked_bag(tmp_path_factory.mktemp("scan")).mcap_path.read_bytes()


def scan(data: bytes) -> Scan:
    return scan_mcap(io.BytesIO(data), len(data))


def test_a_complete_file_is_readable_to_its_end(data):
    assert MAGIC == MCAP_MAGIC
    assert scan(data) == Scan(len(data), True, "")


def test_a_file_cut_short_is_readable_to_its_last_complete_record(data):
    chunk = next((at, end) for op, at, end in heads(data) if op == 0x06)
    assert scan(data[:chunk[0]]) == Scan(chunk[0], False, f"no footer or summary: file ends after {chunk[0]} "
                                                          "bytes, at a record boundary (recording stopped uncleanly)")
    assert scan(data[:chunk[0] + 4]) == Scan(chunk[0], False, f"file ends inside a record header at offset "
                                                              f"{chunk[0]}")
    present = chunk[1] - chunk[0] - 9 - 10
    assert scan(data[:chunk[1] - 10]) == Scan(chunk[0], False, f"file ends inside a Chunk record at offset "
                                                               f"{chunk[0]} ({present} of {present + 10} bytes "
                                                               "present)")
    assert scan(data[:chunk[1]]).readable_end == chunk[1]


def test_a_zero_filled_or_unassigned_tail_ends_the_readable_part(data):
    at = heads(data)[3][1]
    assert scan(data[:at] + bytes(100)) == Scan(at, False, f"invalid record opcode 0x00 at offset {at}")
    assert scan(data[:at] + b"\x10" + bytes(8)) == Scan(at, False, f"invalid record opcode 0x10 at offset {at}")
    assert scan(data[:at] + b"\x7f" + bytes(8)).reason == f"invalid record opcode 0x7f at offset {at}"
    custom = b"\x80" + struct.pack("<Q", 3) + b"abc"        # opcodes from 0x80 are the user's: skipped
    assert scan(data[:at] + custom) == Scan(at + len(custom), False, f"no footer or summary: file ends after "
                                            f"{at + len(custom)} bytes, at a record boundary (recording stopped "
                                            "uncleanly)")
    assert scan(data[:at] + custom[:-1]).reason == f"file ends inside a record record at offset {at} (2 of 3 " \
                                                   "bytes present)"


def test_a_footer_must_be_followed_by_the_closing_magic(data):
    footer = next(end for op, _, end in heads(data) if op == 0x02)
    assert scan(data[:footer] + b"\x89MCAP0\r") == Scan(footer, False, "footer is not followed by the closing magic")
    assert scan(data[:footer] + b"garbage!") == Scan(footer, False, "footer is not followed by the closing magic")


def test_the_magic_or_a_prefix_of_it_or_no_mcap_at_all(data):
    assert scan(b"") == Scan(0, False, "file ends inside the opening magic (0 bytes)")
    assert scan(MCAP_MAGIC[:5]) == Scan(0, False, "file ends inside the opening magic (5 bytes)")
    assert scan(MCAP_MAGIC).reason == "no footer or summary: file ends after 8 bytes, at a record boundary " \
                                      "(recording stopped uncleanly)"
    for not_mcap in (b"PK\x03\x04zipfile", b"\x89MCAP1\r\n" + data[8:]):
        with pytest.raises(McapError, match=r"^not an MCAP file \(bad magic\)$"):
            scan(not_mcap)


def test_the_records_are_those_of_the_readable_part(tmp_path, data):
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:len(data) // 2])
    got, found, late = readable_records(cut)
    assert found == scan(data[:len(data) // 2])
    assert list(got) == list(records(cut, found.readable_end)) and late() == ""
    (tmp_path / "empty.mcap").write_bytes(MCAP_MAGIC[:3])
    got, found, late = readable_records(tmp_path / "empty.mcap")
    assert list(got) == [] and found.readable_end == 0 and late() == ""


def test_a_corrupt_chunk_ends_the_records_and_says_why(tmp_path, data):
    chunk = next(at for op, at, _ in heads(data) if op == 0x06)
    damaged = bytearray(data)
    struct.pack_into("<I", damaged, chunk + 9 + 24, 12345)    # the chunk's CRC of its uncompressed records
    path = tmp_path / "bad.mcap"
    path.write_bytes(bytes(damaged))
    got, found, late = readable_records(path)
    before = list(got)
    assert found.complete and late().startswith("unreadable record: MalformedMcap: a chunk's CRC does not match "
                                                 "(expected 12345, computed ")
    with pytest.raises(MalformedMcap):
        list(records(path, found.readable_end))
    assert all(type(r).__name__ != "RecordMessage" for r in before)    # the damaged chunk is the first


def test_a_bounded_view_reads_no_further_than_its_limit():
    view = Bounded(io.BytesIO(b"0123456789"), 6)
    assert view.read(2) == b"01" and view.read(10) == b"2345" and view.read(1) == b"" and view.read() == b""
    assert Bounded(io.BytesIO(b"0123456789"), 4).read() == b"0123"
    assert Bounded(io.BytesIO(b"01"), 4).read(-1) == b"01"
