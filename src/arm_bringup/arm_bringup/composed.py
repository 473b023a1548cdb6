"""`composed`: every node of a run as a separate rclpy node in ONE process, on one EventsExecutor.

Same nodes, parameter files, topics and recording as the distributed launch; only the process boundary
goes (messages still pass through the middleware). Each node is built by the `node_factory` of the
console script `ros2 run <package> <executable>` would start (`arm_common.system.node_factory`).

    composed --manifest nodes.json     (written by the launcher: [{package, executable, name, params}])
"""
from __future__ import annotations

import argparse
import json
import signal
import sys

import rclpy
import rclpy.experimental
import rclpy.signals

from arm_common.node_runtime import EXIT_BAD_PARAMETER, NodeStartError, spin_until_done
from arm_common.system import node_factory


def run(manifest: list[dict]) -> int:
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    executor = rclpy.experimental.EventsExecutor()
    nodes = {}
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.append(signum))
    try:
        for entry in manifest:
            factory = node_factory(entry["package"], entry["executable"])
            options = {"cli_args": ["--ros-args", "-r", f"__node:={entry['name']}",
                                    "--params-file", entry["params"]]}
            if entry["executable"] == "recorder":
                options.update(own_signals=False, composed=True)
            node = factory(**options)
            nodes[entry["name"]] = node
            executor.add_node(node)
        for node in nodes.values():
            node.on_built()
        sim, recorder = nodes["sim"], nodes.get("recorder")
        spin_until_done(executor, sim, interrupted=lambda: bool(stop))
        code = sim.exit_code if not stop else 130
        # The run is over: every node keeps spinning until the recorder has drained its queue and closed.
        if recorder is not None:
            if stop:
                recorder.on_signal()
            spin_until_done(executor, recorder)
        return code
    except NodeStartError as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_BAD_PARAMETER
    finally:
        for node in nodes.values():
            node.close()
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()


def main(argv=None):
    ap = argparse.ArgumentParser(prog="composed")
    ap.add_argument("--manifest", required=True)
    args, _ = ap.parse_known_args(argv)
    with open(args.manifest) as f:
        sys.exit(run(json.load(f)))
