"""The bag reader (arm_recording.bag_reader) fuzzed: random, truncated and bit-flipped copies of a real bag.

Only the documented errors come out (McapError for a file that is no MCAP at all), never another exception;
what is readable is read, and a damaged file says it was cut short. Every example has a deadline, so a hang fails
too (known_bags.fuzz_profile).
"""
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

pytest.importorskip("mcap")
from mcap.exceptions import McapError  # noqa: E402

from arm_recording.bag_reader import read_bag  # noqa: E402
from arm_recording.readable_part import scan_mcap  # noqa: E402
from known_bags import MCAP_MAGIC, damaged, fuzz_profile  # noqa: E402
from known_bags import written_bag, written_mcap_bytes  # noqa: E402, F401  (the fixtures bag, mcap_bytes)

PROFILE = fuzz_profile()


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
            assert not damaged_bytes.startswith(MCAP_MAGIC)    # only a file that is not MCAP at all
            return
        event("truncated" if got.truncated else "complete")
        total = sum(len(v) for v in got.messages.values()) + sum(got.undecodable.values())
        assert total <= 4 * 40 + 10    # never more messages than were written (random bytes hold few)
        if damaged_bytes != mcap_bytes:
            with open(path, "rb") as f:
                if not scan_mcap(f, len(damaged_bytes)).complete:
                    assert got.truncated and got.truncation_reason
