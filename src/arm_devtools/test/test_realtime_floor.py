"""arm_devtools.realtime_floor, the machine's real-time floor: its loop and its summary (no ROS)."""
import numpy as np
import pytest

from arm_devtools import realtime_floor


def test_the_summary_counts_the_ticks_later_than_each_share_of_the_period():
    Ts = 1e-3
    late = np.array([0.0, 1e-4, 3e-4, 6e-4, 2e-3])
    figures = realtime_floor.summary(late, Ts)
    assert figures["ticks"] == 5
    assert figures["later_than"] == {"0.25 Ts": 3, "0.5 Ts": 2, "1 Ts": 1}
    # linear between the 4th and 5th of 5: 0.6 + 0.96 · 1.4 ms and 0.6 + 0.996 · 1.4 ms
    assert figures["late_ms"] == {"p50": 0.3, "p99": pytest.approx(1.944), "p99.9": pytest.approx(1.9944),
                                  "max": 2.0}


def test_the_loop_ticks_every_period_and_never_before_its_deadline():
    late, refused = realtime_floor.wake_lateness(0.2, 2e-3, beside_python=True)
    assert late.size == 100
    assert np.all(late >= 0.0)
    assert all(isinstance(sentence, str) for sentence in refused)


def test_the_loop_takes_the_sims_priority_and_cpu_and_counts_at_a_quarter_a_half_and_a_whole_period():
    assert (realtime_floor.PRIORITY, realtime_floor.CPU) == (80, 1)
    assert realtime_floor.THRESHOLDS == (0.25, 0.5, 1.0)


def test_the_loop_alone_ticks_as_often_and_the_busy_thread_is_gone_after():
    import threading
    before = threading.active_count()
    late, _ = realtime_floor.wake_lateness(0.05, 1e-3, beside_python=False)
    assert late.size == 50 and threading.active_count() == before
    with realtime_floor.BusyPython() as busy:
        assert busy._thread.is_alive() and threading.active_count() == before + 1
    assert not busy._thread.is_alive()


def test_the_rounds_interleave_the_two_loops_and_gather_what_was_refused(monkeypatch):
    calls = []

    def lateness(seconds, Ts, beside_python, cpu):
        calls.append((seconds, Ts, beside_python, cpu))
        return np.array([0.0, 2e-3]), ["b refused"] if beside_python else ["a refused", "b refused"]
    monkeypatch.setattr(realtime_floor, "wake_lateness", lateness)
    runs, refused = realtime_floor.measure(2.0, 1e-3, 2, 0)
    assert calls == [(2.0, 1e-3, False, 0), (2.0, 1e-3, True, 0)] * 2
    assert refused == ["a refused", "b refused"]
    assert list(runs) == ["alone", "beside Python"] and len(runs["alone"]) == 2
    assert runs["alone"][0] == realtime_floor.summary(np.array([0.0, 2e-3]), 1e-3)


FIGURES = {"ticks": 100, "late_ms": {"p50": 0.01, "p99": 0.5, "p99.9": 0.9, "max": 2.0},
           "later_than": {"0.25 Ts": 5, "0.5 Ts": 2, "1 Ts": 1}}


def test_the_text_says_the_loop_each_refusal_and_each_rounds_figures():
    assert realtime_floor.text({"alone": [FIGURES], "beside Python": [FIGURES]}, ["SCHED_FIFO 80: not permitted"],
                               20.0, 1e-3, 1) == [
        "wake-up lateness of an empty 1/Ts loop on CPU 1, Ts = 1 ms, 20 s a run",
        "  (the machine refused: SCHED_FIFO 80: not permitted)",
        "  alone          p50 0.010, p99 0.500, p99.9 0.900, max 2.000 ms; ticks > 0.25 Ts: 5, > 0.5 Ts: 2, > 1 Ts: 1 "
        "(of 100)",
        "  beside Python  p50 0.010, p99 0.500, p99.9 0.900, max 2.000 ms; ticks > 0.25 Ts: 5, > 0.5 Ts: 2, > 1 Ts: 1 "
        "(of 100)"]


def test_the_command_line_prints_the_text_or_one_json_object(monkeypatch, capsys):
    import json
    asked = []
    monkeypatch.setattr(realtime_floor, "measure", lambda *a: asked.append(a) or ({"alone": [FIGURES]}, ["x"]))
    assert realtime_floor.main(["--json"]) == 0
    assert asked == [(20.0, 0.001, 2, 1)]
    assert json.loads(capsys.readouterr().out) == {"Ts": 0.001, "seconds": 20.0, "cpu": 1, "refused": ["x"],
                                                   "runs": {"alone": [FIGURES]}}
    assert realtime_floor.main(["--seconds", "3", "--Ts", "0.002", "--rounds", "1", "--cpu", "0"]) == 0
    assert asked[-1] == (3.0, 0.002, 1, 0)
    assert capsys.readouterr().out.splitlines()[0] == ("wake-up lateness of an empty 1/Ts loop on CPU 0, Ts = 2 ms, "
                                                       "3 s a run")


def test_the_help_says_the_cpu_option(capsys):
    with pytest.raises(SystemExit):
        realtime_floor.main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--cpu CPU the CPU the loop is pinned to (the sim's: 1)" in text
    assert "The machine's own real-time floor: how late a thread that does nothing but wake up at 1 kHz is woken." \
        in text
