"""The middleware's ceiling (arm_devtools.middleware_floor): the topology each variant runs, each role's answers
with a stand-in node and real CDR stamps, the payloads at their real sizes, and one variant for real over DDS."""
import json

import pytest

from arm_common import cdr
from arm_devtools import middleware_floor as floor


def test_the_variants_are_the_stacks_topology_and_its_parts():
    assert floor.VARIANTS["full"][0] == tuple(floor.ROLES) and floor.VARIANTS["full_best_effort"][1] == "best_effort"
    assert floor.VARIANTS["chain_only"] == (("sim", "lqr_pid", "current_driver"), "reliable")
    assert floor.groups_of("chain_only") == (("sim",), ("lqr_pid",), ("current_driver",))
    assert floor.groups_of("containers") == (("sim", "current_driver"), ("reference", "lqr_pid", "feedforward"),
                                             ("recorder",))
    assert floor.groups_of("composed") == (tuple(floor.ROLES),)


def test_processes_are_named_as_the_launcher_names_them():
    assert floor.process_name(("sim",)) == "sim"
    assert floor.process_name(tuple(floor.ROLES)) == "composed"
    assert floor.process_name(("sim", "current_driver")) == "sim+current_driver"


def test_a_role_waits_only_for_inputs_someone_in_the_run_sends():
    full, chain = floor.VARIANTS["full"][0], floor.VARIANTS["chain_only"][0]
    assert floor.inputs("current_driver", full) == ("/joint_states", "/arm/current/feedback",
                                                    "/arm/current/feedforward")
    assert floor.inputs("current_driver", chain) == ("/joint_states", "/arm/current/feedback")
    assert floor.inputs("lqr_pid", chain) == ("/joint_states",)
    assert floor.readers("sim", full) == {"/clock": 2, "/joint_states": 3}
    assert floor.readers("sim", chain) == {"/clock": 0, "/joint_states": 2}


class Publisher:
    def __init__(self, topic, sent, matched=1):
        self.topic, self.sent, self.matched = topic, sent, matched

    def publish(self, data):
        self.sent.append((self.topic, cdr.stamp_of(data)))

    def get_subscription_count(self):
        return self.matched


class Node:
    """What a Responder uses of its node: endpoints, the graph, and `done`."""

    def __init__(self, names=(), command_publishers=1):
        self.sent, self.subscriptions, self.publishers, self.done = [], {}, {}, False
        self.names, self.command_publishers = list(names), command_publishers

    def create_publisher(self, msg_type, topic, qos):
        self.publishers[topic] = Publisher(topic, self.sent)
        return self.publishers[topic]

    def create_subscription(self, msg_type, topic, callback, qos, raw):
        assert raw
        self.subscriptions[topic] = callback

    def count_publishers(self, topic):
        return self.command_publishers

    def get_node_names(self):
        return self.names


ENCODE = {t: cdr.encode_clock for t in ("/clock", "/joint_states", "/arm/reference", "/arm/current/feedback",
                                        "/arm/current/feedforward", "/arm/motor_command")}
MS = floor.TS_NS


def responder(role, variant="full", seconds=60.0, node=None):
    node = node or Node()
    return floor.Responder(node, role, floor.VARIANTS[variant][0], seconds, ENCODE, None, object), node


def test_a_controller_answers_a_stamp_once_every_input_of_it_has_come():
    ctl, node = responder("lqr_pid")
    assert sorted(node.subscriptions) == ["/arm/reference", "/joint_states"]
    node.subscriptions["/joint_states"](cdr.encode_clock(2 * MS))
    assert node.sent == []
    node.subscriptions["/arm/reference"](cdr.encode_clock(2 * MS))
    assert node.sent == [("/arm/current/feedback", 2 * MS)] and ctl.pending == {}


def test_the_reference_answers_one_step_ahead_and_step_0_itself_too():
    _, node = responder("reference")
    node.subscriptions["/clock"](cdr.encode_clock(0))
    assert node.sent == [("/arm/reference", 0), ("/arm/reference", MS)]
    node.subscriptions["/clock"](cdr.encode_clock(MS))
    assert node.sent[2:] == [("/arm/reference", 2 * MS)]


def test_the_recorder_only_reads():
    _, node = responder("recorder")
    assert len(node.subscriptions) == 6 and node.publishers == {}
    for callback in node.subscriptions.values():
        callback(cdr.encode_clock(0))
    assert node.sent == []


def test_the_sim_steps_on_each_command_of_its_step_and_ends_after_its_seconds(capsys):
    sim, node = responder("sim")
    sim.start()
    assert node.sent == [("/clock", 0), ("/joint_states", 0)]
    node.subscriptions["/arm/motor_command"](cdr.encode_clock(5 * MS))    # not its step: stale
    node.subscriptions["/arm/motor_command"](cdr.encode_clock(0))
    assert node.sent[2:] == [("/clock", MS), ("/joint_states", MS)] and sim.k == 1
    sim.seconds = 0.0
    node.subscriptions["/arm/motor_command"](cdr.encode_clock(MS))
    assert node.done and len(node.sent) == 4
    figures = json.loads(capsys.readouterr().out)
    assert figures["steps"] == 2 and figures["wall_s"] >= 0 and figures["cpu_s"] > 0


def test_the_sim_starts_once_its_readers_the_command_and_every_member_are_there():
    members = floor.VARIANTS["chain_only"][0]
    sim, node = responder("sim", "chain_only", node=Node(names=members))
    assert not sim.ready()                                # lqr_pid and the driver read /joint_states: 2 needed
    node.publishers["/joint_states"].matched = 2
    assert sim.ready()
    node.names = ["sim", "lqr_pid"]
    assert not sim.ready()
    node.names, node.command_publishers = list(members), 0
    assert not sim.ready()


def test_the_payloads_are_the_real_messages_of_each_topic_stamped():
    pytest.importorskip("rclpy")
    encode = floor.payloads()
    assert set(encode) == set(ENCODE)
    for topic, fn in encode.items():
        assert cdr.stamp_of(fn(7 * MS)) == 7 * MS, topic
    assert len(encode["/arm/motor_command"](0)) > len(encode["/clock"](0))


def test_a_variant_runs_for_real_and_reports_its_rate_and_cpu():
    pytest.importorskip("rclpy")
    result = floor.run_variant("composed", 1.0)
    assert result["variant"] == "composed" and result["steps_per_s"] > 10
    assert list(result["cpu_us_per_step"]) == ["composed"] and result["cpu_us_per_step"]["composed"] > 0


def test_flex2s_payloads_are_the_bytes_its_nodes_send():
    """The default shape against the messages built as flex2's policy-mode nodes build them (4 joints, 2 motors)."""
    np = pytest.importorskip("numpy")
    from arm_common import messages
    from arm_common.motor_law import MotorLaw
    joints, motors = ("link1", "link2", "motor1", "motor2"), ("motor1", "motor2")
    law = MotorLaw(current=np.zeros(2), gain=np.zeros((2, 8)), reference=np.zeros(8), reference_rate=np.zeros(8),
                   current_limit=np.inf)
    expected = {"/clock": cdr.encode_clock(3 * MS),
                "/joint_states": messages.joint_state(3 * MS, joints, np.zeros(4), np.zeros(4), np.zeros(4)),
                "/arm/reference": messages.reference_message(3 * MS, joints, np.zeros(8), np.zeros(8)),
                "/arm/current/feedback": messages.law_message(3 * MS, joints, motors, law),
                "/arm/current/feedforward": messages.joint_state(3 * MS, motors, effort=np.zeros(2)),
                "/arm/motor_command": messages.law_message(3 * MS, joints, motors, law)}
    assert {t: fn(3 * MS) for t, fn in floor.payloads().items()} == expected
    assert floor.Shape().names() == (joints, motors)


def decoded(encode, topic):
    reader = cdr.trajectory_reader() if topic == "/arm/reference" else cdr.joint_state_reader()
    return reader(encode[topic](5 * MS))


def test_a_zoh_shape_sends_a_current_per_motor_and_every_joints_state():
    encode = floor.payloads(floor.Shape(tuple(f"j{i}" for i in range(14)), tuple(f"m{i}" for i in range(7)), "zoh"))
    state = decoded(encode, "/joint_states")
    assert state.name == tuple(f"j{i}" for i in range(14)) and state.stamp_ns == 5 * MS
    assert [len(state.position), len(state.velocity), len(state.effort)] == [14, 14, 14]
    reference = decoded(encode, "/arm/reference")
    assert len(reference.joint_names) == len(reference.positions) == len(reference.accelerations) == 14
    for topic in ("/arm/current/feedback", "/arm/current/feedforward", "/arm/motor_command"):
        sent = decoded(encode, topic)
        assert sent.name == tuple(f"m{i}" for i in range(7)), topic
        assert [len(sent.position), len(sent.velocity), list(sent.effort)] == [0, 0, [0.0] * 7], topic


def test_a_policy_shape_sends_the_labelled_law_of_its_joints_and_motors():
    """n joints and m motors: n references, n·m gains and m currents, each entry its three values."""
    encode = floor.payloads(floor.Shape(("a", "b", "c"), ("u", "v")))
    law = decoded(encode, "/arm/motor_command")
    assert law.name == ("ref/a", "ref/b", "ref/c", "gain/u/a", "gain/u/b", "gain/u/c", "gain/v/a", "gain/v/b",
                        "gain/v/c", "current/u", "current/v")
    assert len(law.position) == len(law.velocity) == len(law.effort) == 3 + 3 * 2 + 2
    assert decoded(encode, "/arm/current/feedback").name == law.name
    assert decoded(encode, "/arm/current/feedforward").name == ("u", "v")


def test_a_shape_is_given_to_a_role_process_by_its_options():
    assert floor.Shape().argv() == ["--command", "policy"]
    assert floor.Shape(("a", "b"), None, "zoh").argv() == ["--joints", "a,b", "--command", "zoh"]
    assert floor.Shape(None, ("u",)).argv() == ["--motors", "u", "--command", "policy"]
    assert floor.Shape(("a",), ("u", "v"), "zoh").argv() == ["--joints", "a", "--motors", "u,v", "--command", "zoh"]
    assert floor.Shape(("a",), None).names()[1] == ("motor1", "motor2")


def test_a_list_of_names_is_split_at_commas_and_none_may_be_empty():
    assert floor.names_option(None, "--joints") is None
    assert floor.names_option("a, b,c", "--joints") == ("a", "b", "c")
    with pytest.raises(ValueError) as empty:
        floor.names_option("a,,b", "--motors")
    assert str(empty.value) == ("--motors = 'a,,b' is invalid: allowed one or more comma-separated names, none "
                                "empty")


def test_every_role_process_gets_the_shape(monkeypatch, tmp_path):
    started = []
    monkeypatch.setattr(floor.subprocess, "Popen", lambda argv, **options: started.append(argv))
    procs, sim = floor.start_processes("containers", 2.0, {}, tmp_path, floor.Shape(("a",), ("u",), "zoh"))
    assert sim == "sim+current_driver" and len(started) == 3
    for argv in started:
        assert argv[-6:] == ["--joints", "a", "--motors", "u", "--command", "zoh"]
    assert [argv[4] for argv in started] == ["sim,current_driver", "reference,lqr_pid,feedforward", "recorder"]


def test_the_command_line_gives_each_variant_the_shape_and_refuses_an_empty_name(monkeypatch, capsys):
    ran = []
    monkeypatch.setattr(floor, "run_variant", lambda v, s, shape: ran.append((v, s, shape)) or {"variant": v})
    assert floor.main(["--json", "--seconds", "3", "--variants", "full", "--joints", "a,b", "--motors", "u",
                       "--command", "zoh"]) == 0
    assert ran == [("full", 3.0, floor.Shape(("a", "b"), ("u",), "zoh"))]
    assert json.loads(capsys.readouterr().out) == [{"variant": "full"}]
    assert floor.main(["--json", "--variants", "full"]) == 0 and ran[-1] == ("full", 10.0, floor.Shape())
    capsys.readouterr()
    assert floor.main(["--joints", ""]) == 2
    assert capsys.readouterr().err == ("middleware_floor: error: --joints = '' is invalid: allowed one or more "
                                       "comma-separated names, none empty\n")


def test_a_role_process_runs_its_roles_with_the_shape(monkeypatch):
    ran = []
    monkeypatch.setattr(floor, "run_roles", lambda roles, variant, seconds, shape: ran.append(
        (roles, variant, seconds, shape)) or 0)
    assert floor.main(["--role", "sim,current_driver", "--variant", "containers", "--seconds", "2", "--motors",
                       "u,v"]) == 0
    assert ran == [(["sim", "current_driver"], "containers", 2.0, floor.Shape(None, ("u", "v")))]
