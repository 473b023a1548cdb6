"""reindex (arm_recording.reindex) fuzzed: random, truncated and bit-flipped copies of a real bag's .mcap.

It refuses what is no MCAP recording (RecordingUnreadable, McapError), leaves a complete file as it is, and
otherwise writes a new, complete file beside the original, which it keeps byte for byte as it was.
"""
import hashlib
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

pytest.importorskip("mcap")
from mcap.exceptions import McapError  # noqa: E402

from arm_common.errors import RecordingUnreadable  # noqa: E402
from arm_recording.bag_reader import read_bag  # noqa: E402
from arm_recording.readable_part import scan_mcap  # noqa: E402
from arm_recording.reindex import reindex  # noqa: E402
from known_bags import MCAP_MAGIC, a_bag_of, damaged, fuzz_profile  # noqa: E402
from known_bags import written_bag, written_mcap_bytes  # noqa: E402, F401  (the fixtures bag, mcap_bytes)

PROFILE = fuzz_profile()


@given(data=st.data())
@settings(PROFILE, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                          HealthCheck.data_too_large])
def test_reindex_keeps_the_original_and_writes_a_complete_new_file(bag, mcap_bytes, data):
    damaged_bytes = data.draw(damaged(mcap_bytes, with_magic=data.draw(st.booleans())))
    with tempfile.TemporaryDirectory() as tmp:
        copy = a_bag_of(Path(tmp), bag, damaged_bytes)
        before = hashlib.sha256(damaged_bytes).hexdigest()
        try:
            reason, target = reindex(copy)
        except (RecordingUnreadable, McapError):
            event("refused: not MCAP")
            assert not damaged_bytes.startswith(MCAP_MAGIC)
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
