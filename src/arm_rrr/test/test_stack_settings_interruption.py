"""arm_rrr.stack_settings, interrupted: a real `arm run` of an optimising case stops on SIGINT or SIGTERM between
two generations, says in one line what was kept, starts no process and caches nothing."""
import os
import signal
import subprocess
import sys

import pytest

from arm_common.errors import EXIT_INTERRUPTED
from arm_rrr.planning.optimum_cache import CACHE_FILE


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
