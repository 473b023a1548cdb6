"""arm_rpp.study: `arm sweep rpp-compare`, the three controllers of the source side by side."""
import json
import math
from pathlib import Path

import pytest

from arm_analysis import report_writer
from arm_rpp import study
from arm_rpp.report import analyse
from arm_rpp.study import COMPARED, SWEEP


def test_sweep_runs_and_summary(tmp_path, twin_recording):
    runs = SWEEP.runs({"duration": 3.0})
    assert [r.overrides["controller"] for r in runs] == ["pid_parallel", "pid_interactive", "lqr"]
    assert [r.name for r in runs] == ["pid_parallel", "pid_interactive", "lqr"]
    assert all(r.scenario == "rpp-step" and r.overrides["duration"] == 3.0 for r in runs)
    with pytest.raises(ValueError, match=r"^rpp-compare sets each run's controller itself; do not --set controller$"):
        SWEEP.runs({"controller": "lqr"})
    reports = {c: json.loads(json.dumps(report_writer.strict(analyse(twin_recording(c))))) for c in
               ("pid_parallel", "pid_interactive", "lqr")}
    text = SWEEP.summarize(reports, {}, tmp_path)  # no recordings there: said, not plotted
    assert "LQR: smoothest torques, joint1 | peak abs u 0.1 against" in text
    assert "not plotted" in text and text.count("| LQR |") == 3


def reports_of(twin_recording, names=("pid_parallel", "pid_interactive", "lqr"), duration=1.0):
    out = {}
    for c in names:
        report = analyse(twin_recording(c, duration=duration))
        report["settings"] = {"step": 10.0, "Ts": 0.001, "duration": duration}
        out[c] = json.loads(json.dumps(report_writer.strict(report)))
    return out


def test_the_summary_of_the_three_controllers(tmp_path, twin_recording, monkeypatch):
    recordings = {c: twin_recording(c, duration=1.0) for c in COMPARED}
    monkeypatch.setattr(study, "load_recording", lambda path: recordings[Path(path).name])
    text = SWEEP.summarize(reports_of(twin_recording), {}, tmp_path)
    lines = text.splitlines()
    assert lines[0] == "# rpp-compare: PID (parallel, interactive) against per-joint LQR"
    assert lines[2].startswith("Step of 10.0 on every joint at t = 0, Ts = 0.001 s, 1.0 s. Each controller runs")
    assert [line for line in lines if line.startswith("## ")] == [
        "## joint1", "## joint2", "## joint3", "## The paper's claims beside the model",
        "## LQR gains: used, published, and the weights that reproduce them"]
    assert "![joint2](compare_joint2.png)" in text and "Failed runs" not in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["compare_joint1.png", "compare_joint2.png",
                                                         "compare_joint3.png"]
    assert any(line.startswith("LQR, joint1: not reached within the run.") for line in lines)
    assert "| joint | used | published |" in text     # the LQR's gains of the run beside the published ones


def test_a_failed_run_and_an_unreadable_recording_are_listed(tmp_path, twin_recording):
    reports = reports_of(twin_recording, ("pid_parallel",), duration=0.3)
    problem = "some output\nstack: node 'rpp_controller' ended during start-up\nmore"
    text = SWEEP.summarize(reports, {"lqr": problem, "pid_interactive": "exit 1"}, tmp_path)
    tail = text.split("## Failed runs\n\n")[1].splitlines()
    assert tail[0] == "- lqr: stack: node 'rpp_controller' ended during start-up"
    assert tail[1] == "- pid_interactive: exit 1"
    assert tail[2].startswith("- pid_parallel: not plotted, its recording is unreadable (")
    assert list(tmp_path.iterdir()) == [] and "| joint | published |" in text      # no LQR run: the gains alone


def test_the_compared_controllers_and_what_json_gives_back():
    assert COMPARED == ("pid_parallel", "pid_interactive", "lqr")
    back = study._from_json({"joint1": {"rise_s": None, "final": 9.0}})
    assert math.isnan(back["joint1"]["rise_s"]) and back["joint1"]["final"] == 9.0
    assert study._headline("") == "" and study._headline("first\nsecond") == "first"
