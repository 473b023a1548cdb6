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
when the launcher stops it (SIGINT/SIGTERM). A recorder that shares its process does not wait for the run's publishers to leave (its
neighbours stay until it is done): it closes the bag once the sim has reported the end and the topics are
quiet. A signal stops the container's other nodes, as it would stop their processes, and lets the recorder
drain and close (exit 130 while the sim ran). A node that ended by itself (the sim) closes as its process would
(its subscribers acknowledge what it sent); one stopped by a signal does not.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import traceback

import rclpy
import rclpy.experimental
import rclpy.signals
from rclpy.task import Future

from arm_common import dds_profile, intra_process
from arm_common.errors import (EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_NODE_FAILED, EXIT_RECORDING,
                                announce_exit_code)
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


def _remove(executor, local: intra_process.IntraProcess, node) -> None:
    local.disconnect(node)
    executor.remove_node(node)
    node.destroy_node()


def _drain(executor, local: intra_process.IntraProcess, nodes: dict, signals: Signals) -> None:
    """Spin until the recorder has closed the bag. On a signal its neighbours stop first, as their processes
    would (a sim still stepping would keep the topics busy), and the recorder drains what it has."""
    recorder = nodes["recorder"]
    if not signals:
        signals.spin_until(executor, recorder.finished)
        local.raise_failure()
    if signals and not recorder.done:
        for name in [n for n in nodes if n != "recorder"]:
            node = nodes.pop(name)
            if node.done:
                node.close()
            _remove(executor, local, node)
        recorder.on_signal()
    while rclpy.ok() and not recorder.done:
        executor.spin_until_future_complete(recorder.finished, timeout_sec=SPIN_TIMEOUT_S)
        local.raise_failure()


def failed_node(err: BaseException, nodes: dict) -> str:
    """The name of the node whose method raised `err` (the innermost frame whose `self` is one of `nodes`)."""
    culprit = "unknown"
    for frame, _ in traceback.walk_tb(err.__traceback__):
        owner = frame.f_locals.get("self")
        culprit = next((name for name, node in nodes.items() if node is owner), culprit)
    return culprit


def run(manifest: list[dict]) -> int:
    dump_stacks_on_request()
    dds_profile.use_fast_announcements()
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    executor = rclpy.experimental.EventsExecutor()
    local = intra_process.install(executor)
    nodes = {}
    signals = Signals()
    code = EXIT_NODE_FAILED   # what an exception that escapes leaves
    try:
        code = _build_and_spin(manifest, executor, local, nodes, signals)
        return code
    except (NodeStartError, LookupError) as err:   # LookupError: an executable without a node_factory
        print(f"error: {err}", file=sys.stderr)
        code = EXIT_BAD_INPUT
        return code
    except Exception as err:   # raised in a node's callback: that node failed, as its own process would have
        traceback.print_exc()
        culprit = failed_node(err, nodes)
        print(f"error: node '{culprit}' raised {type(err).__name__} in a callback: {err}; its neighbours "
              "stop, the recorder closes the bag", file=sys.stderr, flush=True)
        if (broken := nodes.pop(culprit, None)) is not None:   # it is in no state to close, nor to go on
            _remove(executor, local, broken)
        if "recorder" in nodes and culprit != "recorder":
            signals.seen.append(signal.SIGTERM)   # as if the launcher had stopped the container
            _drain(executor, local, nodes, signals)
        code = EXIT_NODE_FAILED
        return code
    finally:
        try:
            local.send_outside_now()   # readers in other processes get the last steps before the nodes close
        except Exception as err:       # noqa: BLE001 - the nodes close all the same
            print(f"error: sending the last messages to readers outside the container failed: {err}",
                  file=sys.stderr, flush=True)
        for node in nodes.values():
            # As in a process of its own; the recorder always closes its bag.
            if node.done or node is nodes.get("recorder"):
                node.close()
        announce_exit_code(code)
        for node in nodes.values():
            local.disconnect(node)
        release_middleware(executor, list(nodes.values()))
        rclpy.get_default_context().destroy()    # the DDS participant goes now: its peers see it leave


def _build_and_spin(manifest: list[dict], executor, local, nodes: dict, signals: Signals) -> int:
    """Build the nodes into `nodes`, spin until the run ends, drain the recorder; the container's exit code."""
    for entry in manifest:
        nodes[entry["name"]] = build_node(entry, alone=len(manifest) == 1)
        executor.add_node(nodes[entry["name"]])
    local.connect()
    for node in nodes.values():
        node.on_built()
    sim, recorder = nodes.get("sim"), nodes.get("recorder")
    ended = Future()   # the sim's end of run, the recorder's end before it (the recording failed), a failure
    for done in [node.finished for node in (sim, recorder) if node is not None] + [local.failed]:
        done.add_done_callback(lambda _: ended.done() or ended.set_result(None))
    signals.spin_until(executor, ended)
    local.raise_failure()
    if sim is not None and recorder is not None and recorder.done and not sim.done:
        # A full disk: the run can no longer be recorded, so it ends here, as the launcher ends a run whose
        # recorder's own process failed. The sim stops without its final status.
        print(f"error: node 'recorder' ended the recording during the run (exit {recorder.exit_code}): "
              "the run stops", file=sys.stderr, flush=True)
        return recorder.exit_code
    code = (sim.exit_code if sim.done else EXIT_INTERRUPTED) if sim is not None else 0
    if recorder is not None:
        _drain(executor, local, nodes, signals)
        if sim is None or (code == 0 and recorder.exit_code == EXIT_RECORDING):
            code = recorder.exit_code   # a recording fault (a full disk, lost messages) is the run's too
    return code


def main(argv=None):
    ap = argparse.ArgumentParser(prog="composed")
    ap.add_argument("--manifest", required=True)
    args, _ = ap.parse_known_args(argv)
    with open(args.manifest) as f:
        code = run(json.load(f))
    # Everything is closed (the bag, the participant). The interpreter's own teardown of numpy, scipy and
    # matplotlib would add about 1.5 s to every run on a loaded 2-core machine, and does nothing for us.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
