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


def test_the_view_ends_on_the_sims_final_status_or_when_the_sim_has_left_the_graph():
    s = LiveState()
    s.on_graph(["recorder"])                  # the sim not yet there: nothing has ended
    assert not s.ended
    s.on_graph(["recorder", "sim"])
    s.on_diagnostic("sim", "stepping", {"steps": "3"})
    assert not s.ended
    s.on_diagnostic("sim", "run complete", {"exit_code": "0"})
    assert s.ended and "sim: run complete" in s.render()

    lost = LiveState()
    lost.on_graph(["sim"])
    lost.on_graph(["recorder"])               # gone, its final status never heard
    assert lost.ended and "without a final status" in lost.render()



def test_a_listener_that_fails_ends_arm_watch_with_its_error(monkeypatch):
    """A dead listener must not look like a quiet run: arm watch would wait for an end it can never see."""
    import pytest

    from arm_bringup import watch

    def broken(self):
        raise RuntimeError("no context")
    monkeypatch.setattr(watch.Watcher, "_run", broken)
    with pytest.raises(RuntimeError, match="no context"):
        watch.watch_domain(7)
