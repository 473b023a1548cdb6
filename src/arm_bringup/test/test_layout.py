"""The `layout` setting: which nodes of a run share a process (arm_bringup.layout, no ROS)."""
import pytest

from arm_bringup.layout import LayoutError, layout_setting, plan, process_name

# flex2 pd_ff in start order: the recorder first, the sim last.
NODES = [("recorder", "arm_recording"), ("reference", "arm_control"), ("lqr_pid", "arm_control"),
         ("feedforward", "arm_control"), ("current_driver", "arm_motor_drive"), ("sim", "arm_sim")]
NAMES = [n for n, _ in NODES]
ALLOWED = ("distributed, composed, containers, or groups of node names: a group's names joined by '+', groups "
           "separated by ',' (e.g. sim+current_driver,recorder)")


def test_distributed_is_a_process_per_node_in_start_order():
    assert plan("distributed", NODES) == [(n,) for n in NAMES]


def test_composed_is_every_node_in_one_process_named_composed():
    assert plan("composed", NODES) == [tuple(NAMES)]
    assert process_name(tuple(NAMES), NAMES) == "composed"


def test_containers_put_the_plant_side_the_controllers_and_the_recorder_apart():
    assert plan("containers", NODES) == [("recorder",), ("reference", "lqr_pid", "feedforward"),
                                         ("current_driver", "sim")]


def test_groups_keep_start_order_and_unnamed_nodes_get_a_process_each():
    groups = plan("sim+current_driver, lqr_pid+feedforward", NODES)
    assert groups == [("recorder",), ("reference",), ("lqr_pid", "feedforward"), ("current_driver", "sim")]
    assert [process_name(g, NAMES) for g in groups] == ["recorder", "reference", "lqr_pid+feedforward",
                                                        "current_driver+sim"]
    # '|' separates groups too (the component-container notation; it needs quoting in a shell).
    assert plan("sim|lqr_pid+feedforward+current_driver|recorder", NODES) == [
        ("recorder",), ("reference",), ("lqr_pid", "feedforward", "current_driver"), ("sim",)]
    assert plan("recorder+sim", NODES)[0] == ("recorder", "sim")


@pytest.mark.parametrize("layout, says", [
    ("sim+nosuch", "no node 'nosuch' in this run (its nodes: recorder, reference, lqr_pid, feedforward, "
                   f"current_driver, sim); allowed {ALLOWED}"),
    ("sim+current_driver,sim+lqr_pid", "node 'sim' is in two groups; a node runs in exactly one process"),
    ("sim+sim", "node 'sim' is twice in one group; a node runs in exactly one process"),
    ("sim++lqr_pid", f"group 1 ('sim++lqr_pid') has an empty node name; allowed {ALLOWED}"),
    ("sim, ", f"group 2 ('') has an empty node name; allowed {ALLOWED}"),
])
def test_a_bad_layout_names_the_setting_and_what_is_wrong(layout, says):
    with pytest.raises(LayoutError) as err:
        plan(layout, NODES)
    assert str(err.value) == f"setting 'layout' = {layout!r} is invalid: {says}"


def test_compose_is_an_alias_of_layout_composed():
    assert layout_setting({}) == "distributed"
    assert layout_setting({"compose": True}) == "composed"
    assert layout_setting({"compose": False}) == "distributed"
    assert layout_setting({"compose": True, "layout": "composed"}) == "composed"
    # compose=false is what the scenario files say by default: an explicit layout decides.
    assert layout_setting({"compose": False, "layout": "containers"}) == "containers"
    assert layout_setting({"compose": False, "layout": "composed"}) == "composed"


@pytest.mark.parametrize("settings, says", [
    ({"compose": "yes"}, "setting 'compose' = 'yes' is invalid: allowed true or false"),
    ({"compose": 1}, "setting 'compose' = 1 is invalid: allowed true or false"),
    ({"layout": True}, f"setting 'layout' = True is invalid: allowed {ALLOWED}"),
    ({"layout": ""}, f"setting 'layout' = '' is invalid: allowed {ALLOWED}"),
    ({"layout": "  "}, f"setting 'layout' = '  ' is invalid: allowed {ALLOWED}"),
    ({"compose": True, "layout": "containers"}, "setting 'compose' = true contradicts layout = 'containers': give "
                                                "one of them (compose=true is layout=composed)"),
])
def test_a_bad_layout_setting_is_refused(settings, says):
    with pytest.raises(LayoutError) as err:
        layout_setting(settings)
    assert str(err.value) == says


def test_a_layout_setting_is_read_without_its_spaces():
    assert layout_setting({"layout": " composed "}) == "composed"
    assert layout_setting({"compose": True, "layout": " composed"}) == "composed"
    assert layout_setting({"compose": None, "layout": "sim+recorder "}) == "sim+recorder"
