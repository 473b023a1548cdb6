"""`composed`: a container process, several nodes of a run as separate rclpy nodes on one EventsExecutor.

Same nodes, parameter files, topics and recording as a process per node; only the process boundary goes.
The per-step topics between the container's own nodes are delivered in-process (`arm_common.intra_process`,
as a ROS 2 component container with intra-process communication), and still published on DDS for every
reader outside it. Each node is built by the `node_factory` of the console script `ros2 run <package>
<executable>` would start (`arm_common.system.node_factory`).

    composed --manifest nodes.json     (written by the launcher: [{package, executable, name, params}])

The container ends as the processes of its nodes would: with the sim's end when it holds the sim (then its
other nodes stop, as the launcher stops theirs), or with a recording that failed before it (a full disk:
exit 5, as the launcher ends a run whose recorder's process fails), else with the recorder's end, else
when the launcher stops it (SIGINT/SIGTERM). A recorder that shares its process does not wait for the run's
publishers to leave (its neighbours stay until it is done): it closes the bag once the sim has reported the
end and the topics are quiet. A signal stops the container's other nodes, as it would stop their processes,
and lets the recorder drain and close (exit 130 while the sim ran). A node that ended by itself (the sim)
closes as its process would (its subscribers acknowledge what it sent); one stopped by a signal does not.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import traceback

import rclpy
import rclpy.experimental
import rclpy.signals
from rclpy.task import Future

from arm_common import dds_profile, intra_process, strict_json
from arm_common.errors import (EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_NODE_FAILED, EXIT_RECORDING,
                                announce_exit_code)
from arm_common.launcher_death import die_with_launcher
from arm_common.node_runtime import SPIN_TIMEOUT_S, NodeStartError, dump_stacks_on_request, release_middleware
from arm_common.system import node_factory


def build_node(entry: dict, alone: bool, **node_options):
    """The node of one manifest entry, built as its own process would build it (`alone`: the only node of
    its process; a recorder with neighbours must not wait for them to leave the graph)."""
    options = {"cli_args": ["--ros-args", "-r", f"__node:={entry['name']}", "--params-file", entry["params"]],
               **node_options}
    if entry["executable"] == "recorder":
        options.update(own_signals=False, composed=not alone)
    return node_factory(entry["package"], entry["executable"])(**options)


class Signals:
    """SIGINT/SIGTERM seen by the container. The EventsExecutor hands control back to Python only once it is
    idle, which a lockstep loop never is, so a signal also completes the future being spun on."""

    def __init__(self):
        self.seen: list[int] = []
        self._waiting: Future | None = None
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

    def _on_signal(self, signum, frame):
        self.seen.append(signum)
        if self._waiting is not None and not self._waiting.done():
            self._waiting.set_result(None)

    def __bool__(self) -> bool:
        return bool(self.seen)

    def spin_until(self, executor, done: Future) -> None:
        """Spin until `done` completes or a signal comes."""
        until = self._waiting = Future()
        done.add_done_callback(lambda _: until.done() or until.set_result(None))
        while rclpy.ok() and not until.done() and not self.seen:
            executor.spin_until_future_complete(until, timeout_sec=SPIN_TIMEOUT_S)


def failed_node(err: BaseException, nodes: dict) -> str:
    """The name of the node whose method raised `err` (the innermost frame whose `self` is one of `nodes`)."""
    culprit = "unknown"
    for frame, _ in traceback.walk_tb(err.__traceback__):
        owner = frame.f_locals.get("self")
        culprit = next((name for name, node in nodes.items() if node is owner), culprit)
    return culprit


class Container:
    """The nodes of one manifest on one executor, from their build to their close.

    Parameters
    ----------
    executor : rclpy.experimental.EventsExecutor
        What spins every node of the container.
    local : arm_common.intra_process.IntraProcess
        The container's in-process delivery of the per-step topics.
    """

    def __init__(self, executor, local: intra_process.IntraProcess):
        self.executor, self.local = executor, local
        self.nodes: dict = {}
        self.removed: dict = {}   # nodes taken out and destroyed (the one that failed, neighbours on a signal)
        self.signals = Signals()

    def run(self, manifest: list[dict]) -> int:
        """Build, spin and close the nodes of `manifest`: the container's exit code."""
        code = EXIT_NODE_FAILED   # what an exception that escapes leaves
        try:
            code = self.build_and_spin(manifest)
        except (NodeStartError, LookupError) as err:   # LookupError: an executable without a node_factory
            print(f"error: {err}", file=sys.stderr)
            code = EXIT_BAD_INPUT
        except Exception as err:   # raised in a node's callback
            code = self.callback_failed(err)
        finally:
            self.close(code)
        return code

    def build(self, manifest: list[dict]) -> None:
        """Every node of the manifest, added to the executor, connected in-process, then told it is built."""
        for entry in manifest:
            self.nodes[entry["name"]] = build_node(entry, alone=len(manifest) == 1)
            self.executor.add_node(self.nodes[entry["name"]])
        self.local.connect()
        for node in self.nodes.values():
            node.on_built()

    def build_and_spin(self, manifest: list[dict]) -> int:
        """Build the nodes, spin until the run ends, drain the recorder; the container's exit code."""
        self.build(manifest)
        sim, recorder = self.nodes.get("sim"), self.nodes.get("recorder")
        self.spin_until_end(sim, recorder)
        if sim is not None and recorder is not None and recorder.done and not sim.done:
            # A full disk: the run can no longer be recorded, so it ends here, as the launcher ends a run whose
            # recorder's own process failed. The sim stops without its final status.
            print(f"error: node 'recorder' ended the recording during the run (exit {recorder.exit_code}): "
                  "the run stops", file=sys.stderr, flush=True)
            return recorder.exit_code
        code = (sim.exit_code if sim.done else EXIT_INTERRUPTED) if sim is not None else 0
        if recorder is not None:
            self.drain()
            if sim is None or (code == 0 and recorder.exit_code == EXIT_RECORDING):
                code = recorder.exit_code   # a recording fault (a full disk, lost messages) is the run's too
        return code

    def spin_until_end(self, sim, recorder) -> None:
        """Until the sim's end of run, the recorder's end before it (the recording failed), a failure in the
        in-process delivery, or a signal."""
        ended = Future()
        for done in [node.finished for node in (sim, recorder) if node is not None] + [self.local.failed]:
            done.add_done_callback(lambda _: ended.done() or ended.set_result(None))
        self.signals.spin_until(self.executor, ended)
        self.local.raise_failure()

    def remove(self, name: str) -> None:
        """Take node `name` out of the container, and destroy it."""
        node = self.removed[name] = self.nodes.pop(name)
        self.local.disconnect(node)
        self.executor.remove_node(node)
        node.destroy_node()

    def spin_once_more(self, future) -> None:
        """One spin towards `future`. The EventsExecutor can still run a timer a node had queued before it was
        removed and destroyed; that callback fails on the destroyed node, which has no say any more."""
        try:
            self.executor.spin_until_future_complete(future, timeout_sec=SPIN_TIMEOUT_S)
        except Exception as err:
            if failed_node(err, self.removed) == "unknown":
                raise
            print(f"a callback of the removed node '{failed_node(err, self.removed)}' failed after its removal "
                  f"({type(err).__name__}: {err}): ignored", file=sys.stderr, flush=True)

    def drain(self) -> None:
        """Spin until the recorder has closed the bag. On a signal its neighbours stop first, as their processes
        would (a sim still stepping would keep the topics busy), and the recorder drains what it has."""
        recorder = self.nodes["recorder"]
        if not self.signals:
            self.signals.spin_until(self.executor, recorder.finished)
            self.local.raise_failure()
        if self.signals and not recorder.done:
            for name in [n for n in self.nodes if n != "recorder"]:
                if self.nodes[name].done:
                    self.nodes[name].close()
                self.remove(name)
            recorder.on_signal()
        while rclpy.ok() and not recorder.done:
            self.spin_once_more(recorder.finished)
            self.local.raise_failure()

    def callback_failed(self, err: Exception) -> int:
        """A node's callback raised `err`: that node failed, as its own process would have; its neighbours stop
        and the recorder closes the bag. The container's exit code (4); its last line names the node (the line
        the launcher quotes)."""
        traceback.print_exc()
        culprit = failed_node(err, self.nodes)
        try:
            if culprit in self.nodes:   # it is in no state to close, nor to go on
                self.remove(culprit)
            if "recorder" in self.nodes and culprit != "recorder":
                self.signals.seen.append(signal.SIGTERM)   # as if the launcher had stopped the container
                self.drain()
        finally:
            print(f"error: node '{culprit}' raised {type(err).__name__} in a callback: {err}; its neighbours "
                  "stop, the recorder closes the bag", file=sys.stderr, flush=True)
        return EXIT_NODE_FAILED

    def close(self, code: int) -> None:
        """Close the nodes as their own processes would (the recorder always closes its bag), announce `code`,
        then release the middleware."""
        try:
            self.local.send_outside_now()   # readers in other processes get the last steps before the nodes close
        except Exception as err:            # noqa: BLE001 - the nodes close all the same
            print(f"error: sending the last messages to readers outside the container failed: {err}",
                  file=sys.stderr, flush=True)
        for node in self.nodes.values():
            if node.done or node is self.nodes.get("recorder"):
                node.close()
        announce_exit_code(code)
        for node in self.nodes.values():
            self.local.disconnect(node)
        release_middleware(self.executor, list(self.nodes.values()))


def run(manifest: list[dict]) -> int:
    """The container of `manifest`'s nodes from start to end: its exit code."""
    dump_stacks_on_request()
    if die_with_launcher():
        return EXIT_INTERRUPTED
    dds_profile.use_fast_announcements()
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    executor = rclpy.experimental.EventsExecutor()
    try:
        return Container(executor, intra_process.install(executor)).run(manifest)
    finally:
        rclpy.get_default_context().destroy()    # the DDS participant goes now: its peers see it leave


def main(argv=None):
    ap = argparse.ArgumentParser(prog="composed")
    ap.add_argument("--manifest", required=True)
    args, _ = ap.parse_known_args(argv)
    with open(args.manifest) as f:
        code = run(strict_json.loads(f.read()))
    # Everything is closed (the bag, the participant). The interpreter's own teardown of numpy, scipy and
    # matplotlib would add about 1.5 s to every run on a loaded 2-core machine, and does nothing for us.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
