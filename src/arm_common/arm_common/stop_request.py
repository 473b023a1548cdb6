"""Stop long work between two of its steps on SIGINT, SIGTERM or SIGHUP, instead of dying in the middle of one.

    with StopOnSignal() as stop:
        optimise(..., should_stop=stop.requested)   # asked between generations

The first signal only sets the request (the work ends at its next check and says what it kept); a second one
raises KeyboardInterrupt at once. Outside the main thread (a Dask worker thread) signals cannot be caught:
the request then stays unset and the process's own handlers apply.
"""
from __future__ import annotations

import signal
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class StopOnSignal:
    def __init__(self):
        self.signals: list[int] = []
        self._old: dict = {}

    def requested(self) -> bool:
        return bool(self.signals)

    def _handler(self, signum, frame):
        self.signals.append(signum)
        if len(self.signals) > 1:
            raise KeyboardInterrupt

    def __enter__(self) -> "StopOnSignal":
        if threading.current_thread() is threading.main_thread():
            self._old = {s: signal.signal(s, self._handler) for s in SIGNALS}
        return self

    def __exit__(self, *exc) -> None:
        for s, old in self._old.items():
            signal.signal(s, old)
        self._old = {}
