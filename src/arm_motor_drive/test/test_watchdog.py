"""The current driver's watchdog (arm_motor_drive.watchdog), without ROS."""
from arm_motor_drive.watchdog import Watchdog

MS = 1_000_000
REQUIRED = ("state", "feedback", "feedforward")
PUBLISHERS = {"feedback": ["lqr_pid"], "feedforward": ["feedforward"]}


def publishers_of(name):
    return PUBLISHERS.get(name, [])


def test_not_armed_before_the_first_answered_step():
    w = Watchdog(1.0)
    assert not w.state_arrived(0, now=0.0, last_answered=None)
    assert w.due(100.0, last_answered=None) is None            # DDS still matching, not a fault


def test_fires_for_the_oldest_unanswered_state_once_it_is_timeout_old():
    w = Watchdog(1.0)
    w.state_arrived(0, 0.0, None)
    w.answered(0)
    w.state_arrived(1 * MS, 10.0, last_answered=0)
    assert w.due(10.99, last_answered=0) is None
    assert w.due(11.0, last_answered=0) == 1 * MS


def test_a_newer_or_resent_state_does_not_restart_the_clock():
    w = Watchdog(1.0)
    w.state_arrived(0, 0.0, None)
    w.answered(0)
    w.state_arrived(1 * MS, 10.0, last_answered=0)
    w.state_arrived(1 * MS, 10.5, last_answered=0)              # the sim re-sent it
    w.state_arrived(2 * MS, 10.8, last_answered=0)              # real time: the sim ticked on
    # The clock runs from 10.0 (step 1's state); the step to answer safely is the newest, step 2.
    assert w.due(11.0, last_answered=0) == 2 * MS


def test_answering_the_waiting_step_hands_the_clock_to_a_newer_waiting_state():
    w = Watchdog(1.0)
    w.state_arrived(0, 0.0, None)
    w.answered(0)
    w.state_arrived(1 * MS, 10.0, 0)
    w.state_arrived(2 * MS, 10.6, 0)
    w.answered(1 * MS)
    assert w.waiting == (2 * MS, 10.6)
    assert w.due(11.5, last_answered=1 * MS) is None and w.due(11.7, last_answered=1 * MS) == 2 * MS
    w.answered(2 * MS)
    assert w.waiting is None and w.due(100.0, last_answered=2 * MS) is None


def test_an_old_state_is_not_fresh_and_does_not_arm_the_clock():
    w = Watchdog(1.0)
    w.state_arrived(0, 0.0, None)
    w.answered(0)
    assert not w.state_arrived(0, 5.0, last_answered=0)          # a re-sent, answered state
    assert w.waiting is None


def test_trip_names_the_silent_inputs_by_their_nodes_and_latches():
    w = Watchdog(0.5)
    w.state_arrived(0, 0.0, None)
    w.answered(0)
    w.state_arrived(20 * MS, 1.0, 0)
    stamp = w.due(1.5, last_answered=0)
    text = w.trip(stamp, REQUIRED, have={"state": None, "feedforward": [0.0, 0.0]}, publishers_of=publishers_of)
    assert w.tripped == ["lqr_pid"]
    assert text == ("watchdog: no feedback for t=0.020000 s within 0.5 s (silent: lqr_pid); safe command sent "
                    "from t=0.020000 s")
    assert w.due(100.0, last_answered=0) is None                 # fired once
    # Latched: every later fresh state is answered at once with the safe command; an answered one is not.
    assert w.state_arrived(21 * MS, 2.0, last_answered=20 * MS)
    assert not w.state_arrived(20 * MS, 2.1, last_answered=20 * MS)


def test_a_silent_input_without_a_publisher_is_named_itself():
    w = Watchdog(0.5)
    w.state_arrived(0, 0.0, None)
    w.answered(0)
    w.state_arrived(1 * MS, 1.0, 0)
    text = w.trip(w.due(2.0, 0), REQUIRED, have={"state": None}, publishers_of=lambda name: [])
    assert w.tripped == ["feedback", "feedforward"] and "(silent: feedback, feedforward)" in text


def armed():
    """A watchdog whose step 0 was answered (so it is armed), timeout 1 s."""
    w = Watchdog(1.0)
    w.state_arrived(0, 0.0, None)
    w.answered(0)
    return w


def test_a_re_sent_newer_state_keeps_its_first_arrival_when_it_takes_over_the_clock():
    w = armed()
    w.state_arrived(1 * MS, 10.0, 0)
    w.state_arrived(2 * MS, 10.5, 0)
    w.state_arrived(2 * MS, 10.9, 0)                             # step 2's state re-sent, still unanswered
    w.answered(1 * MS)
    assert w.waiting == (2 * MS, 10.5)


def test_an_older_state_arriving_late_is_not_the_newest():
    w = armed()
    w.state_arrived(2 * MS, 10.0, 0)
    w.state_arrived(1 * MS, 10.1, 0)                             # reordered: older, after the newer one
    assert w.latest == (2 * MS, 10.0) and w.due(11.0, last_answered=0) == 2 * MS


def test_answering_an_older_step_leaves_the_waiting_one_waiting():
    w = armed()
    w.state_arrived(2 * MS, 10.0, 0)
    w.state_arrived(3 * MS, 10.5, 0)
    w.answered(1 * MS)
    assert w.waiting == (2 * MS, 10.0)
    w.answered(3 * MS)
    w.answered(3 * MS)                                          # nothing waits any more: no effect
    assert w.waiting is None


def test_a_step_answered_meanwhile_clears_the_clock_and_the_next_state_arms_it_again():
    w = armed()
    w.state_arrived(1 * MS, 10.0, 0)
    assert w.due(20.0, last_answered=1 * MS) is None and w.waiting is None
    w.state_arrived(2 * MS, 21.0, 1 * MS)
    assert w.waiting == (2 * MS, 21.0) and w.due(22.5, last_answered=1 * MS) == 2 * MS


def test_the_text_names_every_silent_input():
    w = armed()
    w.state_arrived(1 * MS, 1.0, 0)
    text = w.trip(w.due(2.0, 0), REQUIRED, have={"state": None}, publishers_of=publishers_of)
    assert text.startswith("watchdog: no feedback, feedforward for t=0.001000 s within 1.0 s (silent: feedforward, "
                           "lqr_pid)")
