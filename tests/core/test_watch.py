from arm_bringup.watch import LiveState


def test_live_state_pairs_state_and_reference_by_stamp_and_renders():
    s = LiveState()
    s.on_reference(10, ["link1", "link2"], [1.0, 2.0])
    s.on_reference(20, ["link1", "link2"], [5.0, 5.0])
    s.on_state(10, ["link1", "link2"], [1.5, 1.0], [3.0, 4.0])
    assert s.errors == {"link1": 0.5, "link2": -1.0}
    s.on_diagnostic("current_driver", "ok", {"steps": "1", "rejected": "2", "saturated": "0"})
    text = s.render()
    assert "link1" in text and "0.5" in text and "rejected 2" in text
