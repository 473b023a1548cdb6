"""benchmarks/realtime_floor.py, the machine's real-time floor: its loop and its summary (no ROS)."""
import importlib.util
from pathlib import Path

import numpy as np

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "realtime_floor.py"
spec = importlib.util.spec_from_file_location("realtime_floor", SCRIPT)
realtime_floor = importlib.util.module_from_spec(spec)
spec.loader.exec_module(realtime_floor)


def test_the_summary_counts_the_ticks_later_than_each_share_of_the_period():
    Ts = 1e-3
    late = np.array([0.0, 1e-4, 3e-4, 6e-4, 2e-3])
    figures = realtime_floor.summary(late, Ts)
    assert figures["ticks"] == 5
    assert figures["later_than"] == {"0.25 Ts": 3, "0.5 Ts": 2, "1 Ts": 1}
    assert figures["late_ms"]["p50"] == 0.3 and figures["late_ms"]["max"] == 2.0


def test_the_loop_ticks_every_period_and_never_before_its_deadline():
    late, refused = realtime_floor.wake_lateness(0.2, 2e-3, beside_python=True)
    assert late.size == 100
    assert np.all(late >= 0.0)
    assert all(isinstance(sentence, str) for sentence in refused)
