"""A container's life with stand-in nodes, executor and in-process delivery (no DDS): how it ends with the sim, the
recorder or a signal, which exit code it gives, what it closes, and which node a callback's exception is pinned
on (arm_bringup.composed). The real containers run in the conformance suite and the fault tests."""
import signal

import pytest

rclpy = pytest.importorskip("rclpy")
from rclpy.task import Future  # noqa: E402

from arm_bringup import composed  # noqa: E402
from arm_common.node_runtime import NodeStartError  # noqa: E402


class Node:
    """What the container asks of a node: its end (`finished`, `done`, `exit_code`) and its hooks."""

    def __init__(self, name, events):
        self.name, self.events = name, events
        self.finished, self.done, self.exit_code = Future(), False, 0

    def finish(self, code=0):
        self.done, self.exit_code = True, code
        self.finished.set_result(None)

    def on_built(self):
        self.events.append(f"{self.name} built")

    def on_signal(self):
        self.events.append(f"{self.name} signalled")

    def close(self):
        self.events.append(f"{self.name} closed")

    def destroy_node(self):
        self.events.append(f"{self.name} destroyed")


class Executor:
    """Each spin runs the next step of the test's script; a spin with nothing left to happen fails the test."""

    def __init__(self, script):
        self.script, self.added, self.removed = list(script), [], []

    def add_node(self, node):
        self.added.append(node.name)

    def remove_node(self, node):
        self.removed.append(node.name)

    def spin_until_future_complete(self, future, timeout_sec):
        assert timeout_sec == composed.SPIN_TIMEOUT_S
        assert self.script, "the container spun on with nothing left to happen"
        self.script.pop(0)()


class Local:
    """The in-process delivery: connected once, a failure it may re-raise, the last sends before the close."""

    def __init__(self, events):
        self.events, self.failed, self.error = events, Future(), None

    def connect(self):
        self.events.append("connected")

    def disconnect(self, node):
        self.events.append(f"{node.name} disconnected")

    def raise_failure(self):
        err, self.error = self.error, None   # once, as the real one
        if err is not None:
            raise err

    def send_outside_now(self):
        self.events.append("sent outside")


@pytest.fixture
def container(monkeypatch, tmp_path):
    """A container of `names` whose executor plays `script` (each a callable), and what happened in it."""
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    monkeypatch.setattr(rclpy, "ok", lambda: True)
    exit_file = tmp_path / "exit_code"
    monkeypatch.setenv("ARM_EXIT_CODE_FILE", str(exit_file))
    released = []
    monkeypatch.setattr(composed, "release_middleware", lambda executor, nodes: released.append(
        [n.name for n in nodes]))

    def make(names, script=lambda nodes, c: []):
        events = []
        nodes = {n: Node(n, events) for n in names}
        built = []
        monkeypatch.setattr(composed, "build_node", lambda entry, alone: built.append(alone) or nodes[entry["name"]])
        c = composed.Container(None, Local(events))
        c.executor = Executor(script(nodes, c))
        manifest = [{"name": n} for n in names]
        return c, nodes, events, manifest, built, lambda: int(exit_file.read_text()), released
    yield make
    for s, handler in old.items():
        signal.signal(s, handler)


def test_a_run_ends_with_the_sim_then_the_recorder_closes_the_bag(container):
    c, nodes, events, manifest, built, announced, released = container(
        ["recorder", "lqr_pid", "sim"], lambda n, c: [lambda: None, lambda: n["sim"].finish(0),
                                                      lambda: n["recorder"].finish(0)])
    assert c.run(manifest) == 0
    assert built == [False, False, False] and c.executor.added == ["recorder", "lqr_pid", "sim"]
    assert events[:4] == ["connected", "recorder built", "lqr_pid built", "sim built"]
    # the sim and the recorder close as their processes would; lqr_pid was never done: not closed
    assert events[4:] == ["sent outside", "recorder closed", "sim closed", "recorder disconnected",
                          "lqr_pid disconnected", "sim disconnected"]
    assert announced() == 0 and released == [["recorder", "lqr_pid", "sim"]]


def test_the_sims_code_is_the_containers(container):
    c, _, _, manifest, _, announced, _ = container(
        ["recorder", "sim"], lambda n, c: [lambda: n["sim"].finish(3), lambda: n["recorder"].finish(0)])
    assert c.run(manifest) == 3 and announced() == 3


def test_a_lone_node_is_built_alone(container):
    c, _, _, manifest, built, _, _ = container(["sim"], lambda n, c: [lambda: n["sim"].finish(0)])
    assert c.run(manifest) == 0 and built == [True]


def test_a_recording_that_fails_before_the_sims_end_stops_the_run_with_its_code(container, capsys):
    c, nodes, events, manifest, _, announced, _ = container(
        ["recorder", "sim"], lambda n, c: [lambda: n["recorder"].finish(5)])
    assert c.run(manifest) == 5 and announced() == 5
    assert capsys.readouterr().err == ("error: node 'recorder' ended the recording during the run (exit 5): the run "
                                       "stops\n")
    assert "sim closed" not in events and "recorder closed" in events


def test_a_recording_fault_at_the_end_is_the_runs(container):
    c, _, _, manifest, _, _, _ = container(
        ["recorder", "sim"], lambda n, c: [lambda: n["sim"].finish(0), lambda: n["recorder"].finish(5)])
    assert c.run(manifest) == 5
    c, _, _, manifest, _, _, _ = container(
        ["recorder", "sim"], lambda n, c: [lambda: n["sim"].finish(4), lambda: n["recorder"].finish(5)])
    assert c.run(manifest) == 4   # a run that had failed already keeps its own code


def test_without_a_sim_the_recorders_code_is_the_containers_and_without_either_0(container):
    c, _, _, manifest, _, _, _ = container(["recorder"], lambda n, c: [lambda: n["recorder"].finish(130)])
    assert c.run(manifest) == 130
    c, _, _, manifest, _, _, _ = container(["lqr_pid"], lambda n, c: [lambda: c.signals.seen.append(15)])
    assert c.run(manifest) == 0


def test_a_signal_stops_the_neighbours_and_lets_the_recorder_drain(container):
    def script(n, c):
        def stopped():
            c.signals._on_signal(signal.SIGTERM, None)
        return [stopped, lambda: n["recorder"].finish(130)]
    c, nodes, events, manifest, _, announced, _ = container(["recorder", "lqr_pid", "sim"], script)
    nodes["lqr_pid"].done = True   # it had ended by itself: it closes as its process would
    assert c.run(manifest) == 130 and announced() == 130
    assert c.executor.removed == ["lqr_pid", "sim"] and list(c.nodes) == ["recorder"]
    assert events[4:10] == ["lqr_pid closed", "lqr_pid disconnected", "lqr_pid destroyed", "sim disconnected",
                            "sim destroyed", "recorder signalled"]


def test_a_signal_completes_the_future_being_spun_on(monkeypatch):
    monkeypatch.setattr(rclpy, "ok", lambda: True)
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        signals = composed.Signals()
        assert not signals and signal.getsignal(signal.SIGTERM) == signals._on_signal
        done = Future()
        spins = []

        class Spinner:
            def spin_until_future_complete(self, future, timeout_sec):
                spins.append(future)
                signals._on_signal(signal.SIGINT, None)
        signals.spin_until(Spinner(), done)
        assert len(spins) == 1 and spins[0].done() and not done.done()
        assert signals and signals.seen == [signal.SIGINT]
        again = Future()
        again.set_result(None)
        signals.spin_until(Spinner(), again)   # done already: no spin
        assert len(spins) == 1
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


def test_a_node_that_refuses_its_parameters_is_bad_input(container, monkeypatch, capsys):
    c, _, events, manifest, _, announced, released = container(["recorder", "sim"])

    def refuses(entry, alone):
        raise NodeStartError("sim: parameter 'Ts' = -1 is invalid")
    monkeypatch.setattr(composed, "build_node", refuses)
    assert c.run(manifest) == 2 and announced() == 2
    assert capsys.readouterr().err == "error: sim: parameter 'Ts' = -1 is invalid\n"
    assert released == [[]]


def test_a_callbacks_exception_fails_its_node_and_the_recorder_still_closes_the_bag(container, capsys):
    def script(n, c):
        def raises():
            n["lqr_pid"].law_step()
        return [raises, lambda: n["recorder"].finish(0)]
    c, nodes, events, manifest, _, announced, _ = container(["recorder", "lqr_pid", "sim"], script)
    Node.law_step = lambda self: 1 / 0   # a method of the node: its frame's `self` names it
    try:
        assert c.run(manifest) == 4 and announced() == 4
    finally:
        del Node.law_step
    err = capsys.readouterr().err
    assert err.endswith("error: node 'lqr_pid' raised ZeroDivisionError in a callback: division by zero; its "
                        "neighbours stop, the recorder closes the bag\n")
    assert "lqr_pid destroyed" in events and "sim destroyed" in events and "recorder closed" in events
    assert "lqr_pid closed" not in events


def test_a_failure_of_the_in_process_delivery_ends_the_spin(container, capsys):
    def script(n, c):
        def fails():
            c.local.error = RuntimeError("a routed reader raised")
            c.local.failed.set_result(None)
        return [fails, lambda: n["recorder"].finish(0)]
    c, nodes, events, manifest, _, _, _ = container(["recorder", "sim"], script)
    assert c.run(manifest) == 4
    assert "error: node 'unknown' raised RuntimeError in a callback: a routed reader raised" in capsys.readouterr().err


def test_a_failed_last_send_outside_does_not_keep_the_nodes_from_closing(container, capsys):
    c, nodes, events, manifest, _, announced, _ = container(
        ["recorder", "sim"], lambda n, c: [lambda: n["sim"].finish(0), lambda: n["recorder"].finish(0)])

    def fails():
        raise OSError("gone")
    c.local.send_outside_now = fails
    assert c.run(manifest) == 0 and announced() == 0
    assert capsys.readouterr().err == ("error: sending the last messages to readers outside the container failed: "
                                       "gone\n")
    assert "recorder closed" in events and "sim closed" in events


def test_a_callbacks_exception_is_pinned_on_its_node():
    class Law:
        def step(self):
            raise ZeroDivisionError("gain")

    class Owner:
        def __init__(self):
            self.law = Law()

        def on_state(self):
            self.law.step()       # the innermost frame is the law's; the node's is the one named

    nodes = {"sim": Owner(), "lqr_pid": Owner()}
    with pytest.raises(ZeroDivisionError) as raised:
        nodes["lqr_pid"].on_state()
    assert composed.failed_node(raised.value, nodes) == "lqr_pid"
    assert composed.failed_node(ValueError("elsewhere"), nodes) == "unknown"


def test_a_manifest_entry_is_built_as_its_own_process_would_build_it(monkeypatch):
    made = []
    monkeypatch.setattr(composed, "node_factory", lambda package, executable: lambda **options: made.append(
        (package, executable, options)) or "node")
    entry = {"package": "arm_control", "executable": "lqr_pid", "name": "ctl", "params": "/p/ctl.yaml"}
    assert composed.build_node(entry, alone=False, context="c") == "node"
    assert made[-1] == ("arm_control", "lqr_pid", {"cli_args": ["--ros-args", "-r", "__node:=ctl", "--params-file",
                                                                "/p/ctl.yaml"], "context": "c"})
    recorder = {"package": "arm_recording", "executable": "recorder", "name": "recorder", "params": "/p/r.yaml"}
    composed.build_node(recorder, alone=False)
    assert made[-1][2]["own_signals"] is False and made[-1][2]["composed"] is True
    composed.build_node(recorder, alone=True)
    assert made[-1][2]["composed"] is False


def test_a_removed_nodes_late_timer_failing_does_not_end_the_drain(container, capsys):
    def script(n, c):
        def raises():
            n["lqr_pid"].law_step()
        return [raises, lambda: n["sim"].destroyed_timer(), lambda: n["recorder"].finish(0)]
    c, nodes, events, manifest, _, announced, _ = container(["recorder", "lqr_pid", "sim"], script)
    Node.law_step = lambda self: 1 / 0
    Node.destroyed_timer = lambda self: (_ for _ in ()).throw(RuntimeError("cannot use Destroyable"))
    try:
        assert c.run(manifest) == 4 and announced() == 4
    finally:
        del Node.law_step, Node.destroyed_timer
    assert list(c.removed) == ["lqr_pid", "sim"] and list(c.nodes) == ["recorder"]
    assert capsys.readouterr().err.splitlines()[-2] == ("a callback of the removed node 'sim' failed after its "
                                                        "removal (RuntimeError: cannot use Destroyable): ignored")


def test_a_live_nodes_failure_in_the_drain_still_ends_the_container(container):
    def script(n, c):
        def raises():
            n["lqr_pid"].law_step()
        return [raises, lambda: n["recorder"].broken()]
    c, nodes, events, manifest, _, announced, _ = container(["recorder", "lqr_pid", "sim"], script)
    Node.law_step = lambda self: 1 / 0
    Node.broken = lambda self: (_ for _ in ()).throw(OSError("disk"))
    try:
        with pytest.raises(OSError, match="disk"):
            c.run(manifest)
    finally:
        del Node.law_step, Node.broken
    assert "recorder closed" in events and announced() == 4   # what an exception that escapes leaves


def test_the_failure_is_the_containers_last_word_after_the_recorder_has_closed(container, capsys):
    def script(n, c):
        def raises():
            n["lqr_pid"].law_step()

        def closes():
            print("[INFO] [recorder]: closed the bag", file=__import__("sys").stderr)
            n["recorder"].finish(0)
        return [raises, closes]
    c, nodes, events, manifest, _, _, _ = container(["recorder", "lqr_pid"], script)
    Node.law_step = lambda self: 1 / 0
    try:
        assert c.run(manifest) == 4
    finally:
        del Node.law_step
    lines = capsys.readouterr().err.splitlines()
    assert lines[-2:] == ["[INFO] [recorder]: closed the bag", "error: node 'lqr_pid' raised ZeroDivisionError in a "
                          "callback: division by zero; its neighbours stop, the recorder closes the bag"]
