"""Test support of arm_rpp's tests: a recording's reading made from the offline twin, the parameters as
docs/parameters.md publishes them, and a harness that runs a node in-process over DDS."""
import math
import os
import re
import time
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[3]


def _literal(text: str):
    """A value as docs/parameters.md writes it (a scenario file's literal)."""
    text = text.strip().strip("`")
    if text.startswith("["):
        return [_literal(item) for item in text[1:-1].split(", ")] if text != "[]" else []
    special = {"null": None, "true": True, "false": False, ".inf": math.inf, "-.inf": -math.inf, '""': ""}
    if text in special:
        return special[text]
    try:
        return float(text)
    except ValueError:
        return text


def _bound(text: str):
    return None if text in ("−∞", "∞") else float(text)


def published_parameters(section: str) -> dict:
    """The rows of docs/parameters.md under the heading `### <section>`: name -> its published type, default,
    unit, range (min, max, length, choices, allow_inf) and description."""
    lines = (REPO / "docs" / "parameters.md").read_text().splitlines()
    rows = {}
    for line in lines[lines.index(f"### {section}") + 1:]:
        if line.startswith("#"):
            break
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        if line.startswith("| `") and len(cells) >= 6:     # not the "runs the shared ones with" table
            name, kind, default, unit, allowed, description = cells[:6]
            bounds = re.search(r"\[(\S+), (\S+)\]", allowed)
            length = re.search(r"length (\d+)", allowed)
            rows[name.strip("`")] = {
                "type": kind, "default": _literal(default), "unit": unit.replace("\\|", "|"),
                "min": _bound(bounds.group(1)) if bounds else None, "max": _bound(bounds.group(2)) if bounds else None,
                "length": int(length.group(1)) if length else None,
                "choices": tuple(re.findall(r"`([^`]*)`", allowed)) if not bounds and not length else (),
                "allow_inf": "`.inf` (unlimited)" in allowed, "description": description.replace("\\|", "|")}
    return rows


def as_published(p) -> dict:
    """A Param in the published row's terms (numbers as floats)."""
    def number(v):
        if isinstance(v, list):
            return [number(x) for x in v]
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v
    return {"type": p.type, "default": number(p.default), "unit": p.unit,
            "min": None if p.min is None else float(p.min), "max": None if p.max is None else float(p.max),
            "length": p.length, "choices": tuple(p.choices), "allow_inf": p.allow_inf, "description": p.description}


@pytest.fixture
def published():
    """published_parameters(section), and as_published(param) to compare a Param with its row."""
    return published_parameters, as_published



def recording(controller="pid_parallel", duration=3.0, dt=1e-3, design=None):
    """A recording as load_recording returns it, from the offline twin (u's last row NaN: after the run)."""
    from arm_rpp.controller import RppController
    from arm_rpp.experiment import simulate_step
    from arm_rpp.model import JOINT_NAMES
    from arm_rpp.report import RppRecording
    ys, us = [], []
    for joint in JOINT_NAMES:
        t, y, u = simulate_step(joint, controller, duration, dt)
        ys.append(y)
        us.append(np.append(u[:-1], np.nan))
    if design is None:
        design = {**RppController(controller).design(), "command": "zoh"}
    return RppRecording(t, np.column_stack(ys), np.full((len(t), 3), 10.0), np.column_stack(us),
                        {"scenario": "rpp-step", "settings": {"controller": controller, "step": 10.0},
                         "window": [0.0, math.inf]}, design, [], False, "")



@pytest.fixture
def twin_recording():
    """recording(controller, duration, dt, design): the offline twin's run as `arm_rpp.report` reads one."""
    return recording


class NodeHarness:
    """A node of this package built in-process in a private ROS context (a leased ROS_DOMAIN_ID, loopback
    only), beside a probe node that publishes real messages to it and records what it answers."""

    def __init__(self, context):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.context = context
        self.executor = SingleThreadedExecutor(context=context)
        self.probe = rclpy.create_node("probe", context=context)
        self.executor.add_node(self.probe)
        self.nodes = []

    def start(self, node_class, **parameters):
        """The node, built with `parameters` as its overrides (as a params file gives them)."""
        from rclpy.parameter import Parameter
        node = node_class(context=self.context,
                          parameter_overrides=[Parameter(k, value=v) for k, v in parameters.items()])
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def publisher(self, msg_type, topic, qos=None):
        from arm_common.node_runtime import RUN_QOS
        return self.probe.create_publisher(msg_type, topic, qos or RUN_QOS)

    def recorder(self, msg_type, topic, qos=None):
        """The messages the probe receives on `topic`, in order (a list that grows as the executor spins)."""
        from arm_common.node_runtime import RUN_QOS
        got = []
        self.probe.create_subscription(msg_type, topic, got.append, qos or RUN_QOS)
        return got

    def spin_until(self, done, timeout=20.0, what="the condition"):
        deadline = time.monotonic() + timeout
        while not done():
            assert time.monotonic() < deadline, f"{what} not met within {timeout} s"
            self.executor.spin_once(timeout_sec=0.02)

    def matched(self, *publishers):
        """Spin until every publisher reaches a subscriber (DDS discovery)."""
        self.spin_until(lambda: all(p.get_subscription_count() > 0 for p in publishers), what="matching")

    def close(self):
        self.executor.shutdown()
        for node in [*self.nodes, self.probe]:
            node.destroy_node()


@pytest.fixture
def ros():
    """A NodeHarness in a private context on a leased domain."""
    rclpy = pytest.importorskip("rclpy")
    from arm_bringup.launcher import DomainLease
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    lease = DomainLease()
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=lease.domain)
    harness = NodeHarness(context)
    try:
        yield harness
    finally:
        harness.close()
        rclpy.shutdown(context=context)
        lease.release()
