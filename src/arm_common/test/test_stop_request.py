"""Long work stops between two of its steps on SIGINT, SIGTERM or SIGHUP (arm_common.stop_request)."""
import signal
import threading

import pytest

from arm_common.stop_request import SIGNALS, StopOnSignal


def test_it_answers_sigint_sigterm_and_sighup():
    assert SIGNALS == (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_the_first_signal_only_asks_the_work_to_stop(signum):
    with StopOnSignal() as stop:
        assert not stop.requested()
        signal.raise_signal(signum)
        assert stop.requested() and stop.signals == [signum]


def test_a_second_signal_stops_at_once():
    with pytest.raises(KeyboardInterrupt):
        with StopOnSignal() as stop:
            signal.raise_signal(signal.SIGTERM)
            signal.raise_signal(signal.SIGINT)
    assert stop.signals == [signal.SIGTERM, signal.SIGINT]


def test_the_handlers_before_it_are_back_afterwards():
    before = {s: signal.getsignal(s) for s in SIGNALS}
    with StopOnSignal() as stop:
        assert all(signal.getsignal(s) == stop._handler for s in SIGNALS)
    assert {s: signal.getsignal(s) for s in SIGNALS} == before
    stop.__exit__(None, None, None)                    # a second exit restores nothing more
    assert {s: signal.getsignal(s) for s in SIGNALS} == before


def test_outside_the_main_thread_it_installs_nothing_and_is_never_requested():
    seen = {}

    def worker():
        with StopOnSignal() as stop:
            seen["handlers"] = {s: signal.getsignal(s) for s in SIGNALS}
            seen["requested"] = stop.requested()
    before = {s: signal.getsignal(s) for s in SIGNALS}
    thread = threading.Thread(target=worker)
    thread.start()
    thread.join()
    assert seen == {"handlers": before, "requested": False}
