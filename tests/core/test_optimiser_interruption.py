"""rrr's optimisation (DE then SLSQP) stops between two generations on SIGINT or SIGTERM, says in one line what
was kept, caches nothing of the stopped search, and shows its progress with an estimate of the time left."""
import os
import signal
import subprocess
import sys

import pytest

from arm_bringup.systems.rrr import OptimiserProgress
from arm_common.errors import EXIT_INTERRUPTED
from arm_control.rrr.planning import (CACHE_FILE, OptimisationInterrupted, OptimisationProgress,
                                      OptimiserSettings, run_case)
from arm_models.rrr.model import RrrParams

PUBLISHED = RrrParams(mass_matrix="published")


def test_should_stop_ends_the_search_after_the_generation_it_answers_and_caches_nothing(tmp_path):
    seen = []

    def stop_after_two():
        return sum(u.stage == "de" for u in seen) >= 2
    with pytest.raises(OptimisationInterrupted) as stopped:
        run_case("1g", PUBLISHED, settings=OptimiserSettings(maxiter=50, popsize=4, tol=0.0), cache_dir=tmp_path,
                 progress=seen.append, duration=0.5, should_stop=stop_after_two)
    assert stopped.value.stage == "de" and stopped.value.iteration == 2 and stopped.value.generations == 50
    assert "after DE generation 2 of at most 50" in str(stopped.value)
    assert [u.stage for u in seen] == ["start", "de", "de"]
    assert not (tmp_path / CACHE_FILE).exists()


def test_the_polish_stops_between_its_iterations_too(tmp_path):
    seen = []
    with pytest.raises(OptimisationInterrupted) as stopped:
        run_case("1g", PUBLISHED, settings=OptimiserSettings(maxiter=1, popsize=4, polish_maxiter=50),
                 cache_dir=tmp_path, progress=seen.append, duration=0.5,
                 should_stop=lambda: any(u.stage == "slsqp" for u in seen))
    assert stopped.value.stage == "slsqp" and "in SLSQP" in str(stopped.value)
    assert not (tmp_path / CACHE_FILE).exists()


def test_progress_gives_a_word_first_then_lines_with_the_time_left(capsys):
    progress = OptimiserProgress(sys.stdout)
    progress(OptimisationProgress("1h", "start", 0, (), float("nan"), 0.0, 40))
    progress(OptimisationProgress("1h", "de", 1, (0.5, 0.1), 40.0, 2.0, 40))
    progress(OptimisationProgress("1h", "de", 2, (0.5, 0.1), 39.0, 4.0, 40))   # within LINE_EVERY_S: quiet
    progress(OptimisationProgress("1h", "de", 40, (0.5, 0.1), 37.0, 80.0, 40))  # the last one always speaks
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3
    assert "optimising k and alpha_1a" in lines[0] and "at most 40 generations" in lines[0] and "Ctrl-C" in lines[0]
    assert "DE generation 1/40" in lines[1] and "ETA at most 1m18s" in lines[1]   # 2 s a generation, 39 left
    assert "DE generation 40/40" in lines[2] and "ETA at most 0s" in lines[2]


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_arm_run_stops_its_optimisation_on_a_signal_and_says_what_was_kept(tmp_path, signum):
    """A real `arm run` of an optimising case: the signal arrives once DE has reported a generation (read from
    its stderr, no clock); the run ends 130 with one line, starts no process and caches nothing."""
    env = {**os.environ, "ARM_CACHE_DIR": str(tmp_path / "cache"), "ARM_LOG_DIR": str(tmp_path / "logs")}
    env.pop("ROS_DOMAIN_ID", None)
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "run", "rrr-square", "--set", "case=1h",
                             "--set", "opt_generations=5000", "--set", "duration=0.5", "--out", str(out)],
                            stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
    said = []
    for line in proc.stderr:
        said.append(line)
        if "DE generation 1/5000" in line:
            proc.send_signal(signum)
            break
    rest, err = proc.communicate(timeout=300)
    said += err.splitlines(keepends=True)
    text = "".join(said)
    assert proc.returncode == EXIT_INTERRUPTED, text
    assert any("optimising k and alpha_1a" in line for line in said) and "Traceback" not in text + rest
    last = [line for line in said if line.strip()][-1]
    assert last.startswith("arm run: interrupted: rrr case 1h: optimisation stopped after DE generation"), text
    assert "not cached" in last and "the same command starts this optimisation again" in last
    assert not (tmp_path / "cache" / CACHE_FILE).exists()
    assert not (out / "run" / "pids.json").exists()   # no node was started
