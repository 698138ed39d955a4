"""Ctrl-C and SIGTERM as a request to end a run, not an exception in the middle of it.

A run on a robot (and ``pico sim serve``) must end the same way whenever the
signal comes: stop the loop, send the last zero Twist, write the report. An
exception raised wherever the main thread happens to be could skip a step;
so while a run goes on, both signals only call ``request_stop("interrupted")``
(which sets a field), and the run's own waits look at it.
"""
from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from typing import Callable, Iterator

#: the signals that end a run
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
INTERRUPTED = "interrupted"


@contextmanager
def stop_on_signals(request_stop: Callable[[str], None]) -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM call ``request_stop("interrupted")``; the old handlers come back
    after it. Outside the main thread (where Python allows no handler) it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame) -> None:      # noqa: ARG001 - the signal module's signature
        request_stop(INTERRUPTED)

    previous = {sig: signal.signal(sig, handler) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


class PendingStop:
    """A request to stop for a link (a robot, a server) that may not exist yet: a request that comes before the
    link exists is kept and passed on when it is attached, so a signal at any moment ends the run."""

    def __init__(self) -> None:
        self.link = None
        self.early: list[str] = []

    def __call__(self, reason: str) -> None:
        if self.link is not None:
            self.link.request_stop(reason)
        else:
            self.early.append(reason)

    def attach(self, link) -> None:
        """From now on requests go to ``link``; the first one that came before goes now."""
        self.link = link
        if self.early:
            link.request_stop(self.early[0])
