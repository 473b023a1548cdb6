from arm_common.lockstep import StampJoin


def test_completes_once_all_inputs_of_a_stamp_arrived_in_any_order():
    j = StampJoin(("state", "reference"))
    assert j.add("reference", 10, "r")[0] == "waiting"
    status, inputs = j.add("state", 10, "s")
    assert status == "complete" and inputs == {"reference": "r", "state": "s"}


def test_duplicates_get_the_cached_answer_and_stale_inputs_are_counted():
    """The stamp just answered is a duplicate, only older ones are stale, and a newer one goes on."""
    j = StampJoin(("state",))
    j.add("state", 10, "s")
    j.answered(10, "answer-10")
    assert j.add("state", 10, "s") == ("duplicate", "answer-10")
    assert j.add("state", 9, "old") == ("stale", None)
    assert j.add("state", 5, "old") == ("stale", None)
    assert j.add("state", 11, "new") == ("complete", {"state": "new"})
    assert j.counters.values == {"duplicate_state": 1, "stale_state": 2}


def test_a_newer_complete_stamp_drops_older_incomplete_ones():
    j = StampJoin(("a", "b"))
    j.add("a", 1, 1)
    j.add("a", 2, 2)
    j.add("a", 3, 3)
    assert j.add("b", 2, 2)[0] == "complete"
    assert list(j.pending) == [3]    # the step and the older one gone, the newer one still waits


def test_a_step_completed_beside_one_newer_step_leaves_that_one_waiting():
    """Two steps pending (the fast path clears only a lone one): the newer keeps its half."""
    j = StampJoin(("a", "b"))
    j.add("a", 1, 1)
    j.add("a", 2, 2)
    assert j.add("b", 1, 1)[0] == "complete"
    assert list(j.pending) == [2] and j.add("b", 2, 2) == ("complete", {"a": 2, "b": 2})


def test_the_required_inputs_keep_their_order():
    """The driver subscribes to, and its watchdog names, the inputs in the order they were given."""
    assert StampJoin(("state", "feedback", "feedforward")).required == ("state", "feedback", "feedforward")


def test_a_long_run_of_answered_steps_leaves_nothing_waiting():
    """Steps answered one after another: none stays pending, so none is ever dropped as incomplete."""
    j = StampJoin(("state", "reference"))
    for stamp in range(200):
        j.add("reference", stamp, "r")
        assert j.add("state", stamp, "s")[0] == "complete"
        j.answered(stamp, stamp)
    assert not j.pending and j.counters.values == {}


def test_a_second_copy_of_a_pending_input_is_counted_and_the_first_kept():
    j = StampJoin(("state", "reference"))
    j.add("state", 3, "first")
    assert j.add("state", 3, "second") == ("waiting", None)
    assert j.counters.values == {"duplicate_state": 1}
    assert j.add("reference", 3, "r") == ("complete", {"state": "first", "reference": "r"})


def test_at_most_64_incomplete_steps_wait_and_the_oldest_goes_first():
    from arm_common.lockstep import PENDING_LIMIT
    assert PENDING_LIMIT == 64    # a stated bound: a step that waits longer than 64 later ones is given up
    j = StampJoin(("a", "b"))
    for stamp in range(64):
        j.add("a", stamp, stamp)
    assert len(j.pending) == 64 and j.counters.values == {}
    j.add("a", 64, 64)
    assert list(j.pending) == list(range(1, 65)) and j.counters.values == {"dropped_incomplete": 1}
    assert j.add("b", 0, 0) == ("waiting", None)   # stamp 0 was dropped: its first half is gone


def test_step_responder_computes_once_and_resends_the_answer_on_a_duplicate_state():
    from arm_common.lockstep import StepResponder
    sent, computed = [], []

    def respond(stamp, inputs):
        computed.append(stamp)
        return f"answer-{stamp}-{inputs['state']}-{inputs['reference']}"
    r = StepResponder(("state", "reference"), respond, sent.append)
    r.offer("reference", 5, "r")
    r.offer("state", 5, "s")
    r.offer("state", 5, "s")          # the simulator re-sent the state
    assert computed == [5] and sent == ["answer-5-s-r", "answer-5-s-r"]
