"""arm_rrr.progress_printer: a word before the optimisation, then a line at most every few seconds with the time
left."""
import math
import sys
import time
from types import SimpleNamespace

import numpy as np
import pytest

from arm_rrr.planning.optimiser import OptimisationProgress
from arm_rrr.progress_printer import (ProgressPrinter, describe_point, describe_result, describe_vertices,
                                      duration_text)


def test_progress_gives_a_word_first_then_lines_with_the_time_left(capsys):
    progress = ProgressPrinter(sys.stdout)
    progress(OptimisationProgress("1h", "start", 0, (), float("nan"), 0.0, 40))
    progress(OptimisationProgress("1h", "de", 1, (0.5, 0.1), 40.0, 2.0, 40))
    progress(OptimisationProgress("1h", "de", 2, (0.5, 0.1), 39.0, 4.0, 40))   # within LINE_EVERY_S: quiet
    progress(OptimisationProgress("1h", "de", 40, (0.5, 0.1), 37.0, 80.0, 40))  # the last one always speaks
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3
    assert "optimising k and alpha_1a" in lines[0] and "at most 40 generations" in lines[0] and "Ctrl-C" in lines[0]
    assert "DE generation 1/40" in lines[1] and "ETA at most 1m18s" in lines[1]   # 2 s a generation, 39 left
    assert "DE generation 40/40" in lines[2] and "ETA at most 0s" in lines[2]


def test_the_other_stages_each_say_one_line(capsys):
    progress = ProgressPrinter(sys.stdout)
    progress(OptimisationProgress("2g", "cached", 0, (math.radians(-24.0),), 37.25, 0.0))
    progress(OptimisationProgress("2g", "slsqp", 0, (0.1,), 40.0, 3.25, 40))
    progress(OptimisationProgress("2g", "done", 12, (0.1,), 39.5, 7.5, 40))
    assert capsys.readouterr().out.splitlines() == [
        "rrr 2g: optimum from the cache: alpha_1A = -24.0000 deg, cost 37.2500 N m",
        f"rrr 2g: SLSQP from alpha_1A = {math.degrees(0.1):.4f} deg, cost 40.0000 N m (3.2 s)",
        f"rrr 2g: optimum alpha_1A = {math.degrees(0.1):.4f} deg, cost 39.5000 N m (7.5 s)"]


def test_the_start_names_what_the_case_optimises(capsys):
    progress = ProgressPrinter(sys.stdout)
    progress(OptimisationProgress("3", "start", 0, (), float("nan"), 0.0, 7))
    progress(OptimisationProgress("1b", "start", 0, (), float("nan"), 0.0, 7))
    assert capsys.readouterr().out.splitlines() == [
        "rrr 3: optimising vertex_alphas: DE, at most 7 generations, then SLSQP (a minute or more; Ctrl-C stops "
        "between generations)",
        "rrr 1b: optimising k: DE, at most 7 generations, then SLSQP (a minute or more; Ctrl-C stops between "
        "generations)"]


def test_a_generation_line_every_few_seconds_whatever_the_stream(capsys, monkeypatch):
    now = [100.0]
    monkeypatch.setattr(time, "monotonic", lambda: now[0])
    progress = ProgressPrinter()                 # stderr
    assert ProgressPrinter.LINE_EVERY_S == 3.0
    for n, at in ((1, 100.0), (2, 102.9), (3, 103.0), (4, 105.0), (5, 106.0)):
        now[0] = at
        progress(OptimisationProgress("1h", "de", n, (0.5, 0.1), 40.0, 2.0 * n, 10))
    lines = capsys.readouterr().err.splitlines()
    assert [line.split("DE generation ")[1].split(":")[0] for line in lines] == ["1/10", "3/10", "5/10"]
    assert lines[0] == ("rrr 1h: DE generation 1/10: best cost 40.0000 N m at k = 0.500000, alpha_1A = "
                        f"{math.degrees(0.1):.4f} deg (2.0 s, ETA at most 18s + SLSQP)")


@pytest.mark.parametrize("seconds, text", [(0.4, "0s"), (59.4, "59s"), (59.6, "1m00s"), (61.0, "1m01s"),
                                           (3599.0, "59m59s"), (3600.0, "1h00m"), (3725.0, "1h02m"),
                                           (86399.0, "23h59m")])
def test_durations_in_words(seconds, text):
    assert duration_text(seconds) == text


def test_what_a_point_and_a_result_say():
    assert describe_vertices(np.radians([0.0, 60.0, 45.0, 22.5, 18.0])) == \
        "alpha(vertices 1,2,3,4,1) = (0.000, 60.000, 45.000, 22.500, 18.000) deg"
    assert describe_point("4", np.radians([1.0, 2.0, 3.0, 4.0, 5.0])) == \
        "alpha(vertices 1,2,3,4,1) = (1.000, 2.000, 3.000, 4.000, 5.000) deg"
    assert describe_point("1b", [0.25]) == "k = 0.250000"
    assert describe_point("1g", [math.radians(-10.0)]) == "alpha_1A = -10.0000 deg"
    assert describe_point("1h", [0.25, math.radians(-10.0)]) == "k = 0.250000, alpha_1A = -10.0000 deg"
    local = SimpleNamespace(vertex_alphas=None, k=0.5, alpha_1a=math.radians(12.5))
    assert describe_result(local) == "k = 0.500000, alpha_1A = 12.5000 deg"
    square = SimpleNamespace(vertex_alphas=tuple(np.radians([15.0, 60.0, 45.0, 22.5, 18.0])), k=None, alpha_1a=0.26)
    assert describe_result(square) == "alpha(vertices 1,2,3,4,1) = (15.000, 60.000, 45.000, 22.500, 18.000) deg"
