"""The launcher from start to account, over stand-in executables (small Python programs installed where `ros2 run`
looks: no ROS, no DDS): the start order, the layouts, the run's folder and files, the domain, the exit codes and
the signals (arm_bringup.launcher)."""
import json
import os
import signal
import sys
import textwrap

import pytest

from arm_bringup import domain_lease, launcher
from arm_bringup.launch_error import LaunchError
from arm_common.system import NodeSpec
from arm_sim.supervisor import END_OF_RUN

# Every stand-in: it notes its start in ORDER_FILE, then plays the nodes it holds (its executable's, or a
# container's manifest's): the recorder makes the bag, the sim steps and ends the run with its `exit_code`, any
# other node waits; each stops with 0 on SIGTERM (`stop_code` says otherwise).
STAND_IN = textwrap.dedent(f"""\
    #!{sys.executable}
    import json, os, signal, sys, time
    from pathlib import Path
    import yaml

    def params(path):
        return next(iter(yaml.safe_load(Path(path).read_text()).values()))["ros__parameters"]

    argv = sys.argv[1:]
    if "--manifest" in argv:
        entries = json.loads(Path(argv[argv.index("--manifest") + 1]).read_text())
        nodes = {{e["name"]: params(e["params"]) for e in entries}}
    else:
        nodes = {{argv[argv.index("-r") + 1].split(":=")[1]: params(argv[argv.index("--params-file") + 1])}}
    with open(os.environ["ORDER_FILE"], "a") as f:
        f.write("+".join(nodes) + " " + os.environ["ROS_DOMAIN_ID"] + "\\n")
    stop_code = max(p.get("stop_code", 0) for p in nodes.values())
    signal.signal(signal.SIGTERM, lambda *a: sys.exit(stop_code))
    for p in nodes.values():
        if p.get("exit_code") == 2:
            print("parameter 'Ts' = -1 is invalid", flush=True)
            sys.exit(2)
    if "recorder" in nodes:
        Path(nodes["recorder"]["bag"]).mkdir()
    if "sim" in nodes:
        sim = nodes["sim"]
        print("progress 0/2", flush=True)
        time.sleep(sim.get("step_s", 0.2))
        print("progress 2/2", flush=True)
        if sim.get("exit_code", 0):
            print("[ERROR] [1.0] [sim]: " + sim.get("reason", "it ended") + "; steps=2", flush=True)
        print("{END_OF_RUN} " + str(sim.get("exit_code", 0)), flush=True)
        sys.exit(sim.get("exit_code", 0))
    while True:
        time.sleep(0.05)
""")
EXECUTABLES = [("arm_recording", "recorder"), ("arm_control", "lqr_pid"), ("arm_sim", "sim"),
               ("arm_bringup", "composed")]


@pytest.fixture
def installed(tmp_path, monkeypatch):
    """The stand-ins installed under a prefix on AMENT_PREFIX_PATH; the domain locks in a folder of ours."""
    prefix = tmp_path / "install"
    for package, executable in EXECUTABLES:
        path = prefix / "lib" / package / executable
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(STAND_IN)
        path.chmod(0o755)
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(prefix))
    monkeypatch.setenv("ORDER_FILE", str(tmp_path / "order"))
    monkeypatch.setattr(domain_lease, "LOCK_DIR", tmp_path / "locks")
    return tmp_path


def nodes(sim=None, controller=None):
    return [NodeSpec("arm_control", "lqr_pid", "lqr_pid", {"Ts": 0.001, **(controller or {})}),
            NodeSpec("arm_sim", "sim", "sim", {"Ts": 0.001, "start_timeout_s": 20.0, **(sim or {})})]


def started(tmp_path) -> list[str]:
    """The processes as they started (their nodes), and the domain each was given."""
    return (tmp_path / "order").read_text().splitlines()


def test_a_run_starts_the_recorder_first_and_the_sim_last_and_accounts_for_it(installed):
    bag = installed / "bags" / "run1"
    told = []
    result = launcher.launch(nodes(), bag, {"scenario": "flex2-point"}, on_domain=told.append)
    assert (result.exit_code, result.message, result.phase, result.step, result.steps) == (
        0, "run complete", "shutdown", 2, 2)
    assert told == [result.domain] and 1 <= result.domain <= 100
    assert sorted(started(installed)) == sorted(f"{n} {result.domain}" for n in ("recorder", "lqr_pid", "sim"))
    assert result.node_exit_codes == {"recorder": 0, "lqr_pid": 0, "sim": 0}
    run = bag / "run"
    assert not (bag.parent / ".run1.run").exists() and not (bag.parent / ".run1.lock").exists()
    info = json.loads((run / "run_info.json").read_text())
    assert info == {"scenario": "flex2-point", "ros_domain_id": result.domain, "layout": "distributed"}
    pids = json.loads((run / "pids.json").read_text())   # in the order the processes were started
    assert list(pids) == ["recorder", "lqr_pid", "sim"] and all(isinstance(p, int) for p in pids.values())
    resources = json.loads((run / "resources.json").read_text())
    assert resources["exit_codes"] == result.node_exit_codes and resources["wall_s"] == result.wall_s
    assert set(resources["peak_rss_kb"]) == set(pids) and resources["cpu_s"] == result.cpu_s
    supervision = json.loads((run / "supervision.json").read_text())
    assert (supervision["code"], supervision["phase"], supervision["message"]) == (0, "shutdown", "run complete")
    assert sorted(p.name for p in (run / "params").iterdir()) == ["lqr_pid.yaml", "recorder.yaml", "sim.yaml"]
    assert (run / "logs" / "sim.log").read_text().startswith("progress 0/2\n")
    recorder = (run / "params" / "recorder.yaml").read_text()
    assert f"bag: {bag}" in recorder and f"run_info: {bag.parent / '.run1.run' / 'run_info.json'}" in recorder


def test_a_container_layout_starts_composed_with_its_manifest(installed):
    bag = installed / "run2"
    result = launcher.launch(nodes(), bag, {}, layout="lqr_pid+sim")
    assert (result.exit_code, result.message) == (0, "run complete")
    assert sorted(started(installed)) == [f"lqr_pid+sim {result.domain}", f"recorder {result.domain}"]
    manifest = json.loads((bag / "run" / "manifests" / "lqr_pid+sim.json").read_text())
    assert [(e["package"], e["executable"], e["name"]) for e in manifest] == [("arm_control", "lqr_pid", "lqr_pid"),
                                                                             ("arm_sim", "sim", "sim")]
    assert manifest[1]["params"] == str(bag.parent / ".run2.run" / "params" / "sim.yaml")
    assert list(json.loads((bag / "run" / "pids.json").read_text())) == ["recorder", "lqr_pid+sim"]


def test_every_node_in_one_process_is_the_container_composed(installed):
    result = launcher.launch(nodes(), installed / "run3", {}, layout="composed")
    assert result.exit_code == 0 and list(result.node_exit_codes) == ["composed"]
    assert json.loads((installed / "run3" / "run" / "run_info.json").read_text())["layout"] == "composed"


def test_the_sims_own_verdict_is_the_runs(installed):
    result = launcher.launch(nodes(sim={"exit_code": 3, "reason": "diverged at t = 0.5 s"}), installed / "r", {})
    assert (result.exit_code, result.message) == (3, "sim ended the run with exit code 3: diverged at t = 0.5 s")
    assert result.node_exit_codes["sim"] == 3


def test_a_node_that_refuses_its_parameters_ends_the_run_with_exit_2(installed):
    result = launcher.launch(nodes(controller={"exit_code": 2}), installed / "r", {})
    assert result.exit_code == 2
    assert result.message == "node 'lqr_pid' rejected its parameters:\nparameter 'Ts' = -1 is invalid"
    assert all(code is not None for code in result.node_exit_codes.values())


def test_a_fault_in_the_shutdown_fails_a_run_that_completed(installed):
    result = launcher.launch(nodes(controller={"stop_code": 1}), installed / "r", {})
    assert result.exit_code == 4
    assert result.message.startswith("the sim completed every step; then\nnode 'lqr_pid' ended while it stopped")


def test_a_signal_stops_the_run_and_the_launchers_handlers_come_back(installed):
    before = signal.getsignal(signal.SIGINT)
    result = launcher.launch(nodes(sim={"step_s": 30.0}), installed / "r", {},
                             progress=lambda log: "progress" in log.read_text() and os.kill(os.getpid(), signal.SIGINT))
    assert (result.exit_code, result.message) == (130, "interrupted by SIGINT")
    assert result.phase == "stepping" and result.node_exit_codes["sim"] == 0
    assert signal.getsignal(signal.SIGINT) is before


def test_a_missing_executable_stops_the_launch_and_every_started_process(installed, monkeypatch):
    (installed / "install" / "lib" / "arm_sim" / "sim").unlink()
    popens = []
    real = launcher.subprocess.Popen
    monkeypatch.setattr(launcher.subprocess, "Popen", lambda *a, **k: popens.append(real(*a, **k)) or popens[-1])
    with pytest.raises(LaunchError, match="^executable arm_sim/sim not found on AMENT_PREFIX_PATH"):
        launcher.launch(nodes(), installed / "r", {})
    assert len(popens) == 2 and all(p.returncode == -signal.SIGKILL for p in popens)   # the recorder, lqr_pid
    assert not (installed / ".r.lock").exists() and not (installed / ".r.run" / "pids.json").exists()
    (lock,) = (installed / "locks").iterdir()        # the run's domain, let go: another run can take it
    domain_lease.DomainLease(int(lock.stem), exact=True).release()


def test_a_bad_layout_is_refused_before_anything_is_made(installed):
    with pytest.raises(LaunchError) as refused:
        launcher.launch(nodes(), installed / "r", {}, layout="sim+nosuch")
    assert refused.value.exit_code == 2 and "no node 'nosuch' in this run" in str(refused.value)
    assert not (installed / ".r.run").exists() and not (installed / "r").exists()
    with pytest.raises(LaunchError) as refused:
        launcher.layout_setting({"compose": "yes"})
    assert refused.value.exit_code == 2 and str(refused.value).startswith("setting 'compose' = 'yes' is invalid")
    assert launcher.layout_setting({"layout": "containers"}) == "containers"


def test_the_users_domain_is_taken_exactly(installed):
    result = launcher.launch(nodes(), installed / "r", {}, domain=77)
    assert result.domain == 77 and {line.split()[1] for line in started(installed)} == {"77"}
    held = domain_lease.DomainLease(77, exact=True)
    with pytest.raises(LaunchError, match="ROS_DOMAIN_ID 77 is in use"):
        launcher.launch(nodes(), installed / "r2", {}, domain=77)
    held.release()


def test_a_second_run_into_the_same_out_is_refused(installed):
    (installed / "r").mkdir()
    with pytest.raises(LaunchError, match="exists already"):
        launcher.launch(nodes(), installed / "r", {})


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_stop_signal_or_a_closed_terminal_is_noted_and_the_handlers_come_back(sig):
    from arm_bringup.launcher import InterruptSignals
    before = {s: signal.getsignal(s) for s in InterruptSignals.SIGNALS}
    with InterruptSignals() as seen:
        signal.raise_signal(sig)
        signal.raise_signal(sig)
        assert seen == [sig, sig]
    assert {s: signal.getsignal(s) for s in InterruptSignals.SIGNALS} == before
