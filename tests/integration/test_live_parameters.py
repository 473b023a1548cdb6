"""Live parameters over real processes: rclpy's parameter client (what `ros2 param set` uses) changes a running
stack. A live change is validated by the node's schema, takes effect at a step boundary, and is recorded on
/arm/run_description with that step's stamp; every other parameter is read-only and refused with the reason."""
import json
import math

import numpy as np
import pytest

from arm_analysis import load

from injector import Injector, wait_until
from test_faults import SAMPLED_RUN, start_run_in

rclpy = pytest.importorskip("rclpy")


def set_parameter(injector, node: str, name: str, value):
    """(successful, reason) of one `ros2 param set /<node> <name> <value>`, through AsyncParameterClient."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    client = AsyncParameterClient(injector.node, node)
    assert client.wait_for_services(timeout_sec=60.0), f"/{node}'s parameter services never appeared"
    future = client.set_parameters([Parameter(name, value=value)])
    wait_until(future.done, what=f"the answer of /{node} to setting {name}")
    (result,) = future.result().results
    return result.successful, result.reason


def test_live_limits_set_point_and_design_take_effect_at_a_step_and_are_recorded(bags, run_domain):
    injector = Injector(run_domain, [])
    out = bags / "live"
    try:
        proc = start_run_in(run_domain, out, "duration=6")
        # Past its first steps, so that the changes below take effect at a step with steps before it (a
        # lockstep run waits at step 0 while the nodes answer service calls: sent at once, all landed there).
        wait_until(lambda: (injector.clock_ns or 0) >= 100_000_000, what="the run to step")
        # Refused: a read-only parameter, a value out of the schema's range, weights of a design not in use.
        ok, reason = set_parameter(injector, "sim", "duration", 5.0)
        assert not ok and "read-only" in reason, reason
        ok, reason = set_parameter(injector, "current_driver", "current_limit", -1.0)
        assert not ok and "current_limit" in reason and "allowed" in reason, reason
        ok, reason = set_parameter(injector, "lqr_pid", "lqr_Q", [1.0] * 8)
        assert not ok and "gains='dlqr'" in reason, reason
        # Accepted: the driver's limit and watchdog, the reference's set point, the dlqr design's weights.
        assert set_parameter(injector, "current_driver", "current_limit", 5.0) == (True, "")
        assert set_parameter(injector, "current_driver", "watchdog_s", 2.5) == (True, "")
        assert set_parameter(injector, "reference", "set_point", [0.9, 1.2]) == (True, "")
        assert set_parameter(injector, "lqr_pid", "dlqr_Q", [1e5, 1.0, 1e5, 1.0, 1e2, 1e-2, 1e2, 1e-2]) == (True, "")
        _, stderr = proc.communicate(timeout=300)
    finally:
        injector.close()
    assert proc.returncode == 0, stderr

    rec = load(out)
    changes = {(c["node"], c["name"]): c for c in rec.parameter_changes}
    assert set(changes) == {("current_driver", "current_limit"), ("current_driver", "watchdog_s"),
                            ("reference", "set_point"), ("lqr_pid", "dlqr_Q")}
    assert changes[("current_driver", "current_limit")]["value"] == 5.0
    assert rec.node("current_driver")["current_limit"] == math.inf    # the start-up value stays known

    # The limit holds from the step it took effect on, and not before (dlqr starts with tens of amperes).
    t_limit = changes[("current_driver", "current_limit")]["t"]
    current = rec.topic("/arm/motor_current")
    after = current.t >= t_limit - 1e-12
    assert after.any() and np.all(np.abs(current.effort[after]) <= 5.0)
    assert np.abs(current.effort[~after]).max() > 5.0

    # The set point: the first reference stamped at the change's time holds it, every one before the old one.
    t_ref = changes[("reference", "set_point")]["t"]
    ref = rec.reference
    assert ref.names == ("link1", "link2", "motor1", "motor2")
    x_ref = ref.position
    new = ref.t >= t_ref - 1e-12
    assert np.allclose(x_ref[new], [0.9, 1.2, 0.9, 1.2]) and new.any()
    assert np.allclose(x_ref[~new], [math.pi / 3, math.pi / 2, math.pi / 3, math.pi / 2])

    # The re-design is on /arm/controller_design too, and the report lists every change.
    designs = [json.loads(msg) for msg in recorded_designs(out)]
    assert len(designs) == 2 and designs[1]["Q"][0] == 1e5 and designs[0]["K"] != designs[1]["K"]
    assert rec.report()["parameter_changes"] == rec.parameter_changes
    assert rec.report()["controller"] == SAMPLED_RUN["controller"]


def recorded_designs(bag):
    from arm_recording.bag_reader import read_bag
    return [m.data for _, m in read_bag(bag, topics=["/arm/controller_design"]).messages["/arm/controller_design"]]
