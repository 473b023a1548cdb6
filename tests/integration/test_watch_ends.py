"""`arm watch --domain N` ends by itself when the run it watches ends."""
import os
import subprocess
import sys
import time

from stack_helpers import REPO


def test_arm_watch_ends_when_the_run_it_watches_ends(tmp_path):
    from arm_bringup.launcher import DomainLease
    lease = DomainLease()   # a domain no other run of ours holds; `arm run` takes it over by name
    domain = lease.domain
    lease.release()
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ARM_LOG_DIR": str(tmp_path / "logs")}
    view = tmp_path / "watch.txt"
    with open(view, "w") as out:
        watch = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "watch", "--domain", str(domain)],
                                 cwd=REPO, env=env, stdout=out, stderr=subprocess.STDOUT)
        # The view is drawn once its node is up: only then can it hear the run's last status.
        while not view.stat().st_size:
            assert watch.poll() is None, view.read_text()
            time.sleep(0.1)
        run = subprocess.run([sys.executable, "-m", "arm_bringup.cli", "run", "flex2-point", "--set",
                              "duration=0.3", "--set", "compose=true", "--no-plots", "--out", str(tmp_path / "run")],
                             cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
        assert run.returncode == 0, run.stderr
        try:
            watch.wait(timeout=120)   # a generous bound: it ends on the sim's final status, not on a clock
        except subprocess.TimeoutExpired:
            watch.kill()
            raise AssertionError(f"arm watch did not end; it showed:\n{view.read_text()[-3000:]}\n"
                                 f"the run said:\n{run.stderr[-3000:]}") from None
    text = view.read_text()
    assert watch.returncode == 0 and "Traceback" not in text
    assert text.strip().splitlines()[-1] == "the run ended"
    assert "sim: run complete" in text
