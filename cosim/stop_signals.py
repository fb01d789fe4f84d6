"""Stop a long run cleanly on a signal.

:class:`StopSignals` turns SIGINT / SIGTERM into a request that a long loop polls
(``cosim.loop.run_scenario`` after every control tick): the run stops at the end of
the tick, writes its log and metrics up to that instant, marks itself
``interrupted``, and the command exits with 128 + the signal number (130 for
SIGINT, 143 for SIGTERM). A second signal stops at once (``KeyboardInterrupt``).
"""

from __future__ import annotations

import signal
import sys
import threading

__all__ = ["StopSignals"]


class StopSignals:
    """While active (``with StopSignals() as stop:``), SIGINT and SIGTERM set a stop
    request instead of killing the process; ``stop()`` is True once one arrived.

    ``signum`` is the first signal received, ``exit_status`` 128 + signum (130 for
    SIGINT, 143 for SIGTERM). A second signal raises ``KeyboardInterrupt`` at once.
    Handlers are installed only in the main thread (elsewhere the object is inert)
    and restored on exit.
    """

    def __init__(self, signals=(signal.SIGINT, signal.SIGTERM), announce: bool = True):
        self.signals = tuple(signals)
        self.announce = announce
        self.signum: int | None = None
        self._old: dict = {}

    def __call__(self) -> bool:
        return self.signum is not None

    @property
    def exit_status(self) -> int | None:
        return None if self.signum is None else 128 + int(self.signum)

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name if self.signum is not None else ""

    def _handle(self, signum, frame) -> None:
        if self.signum is not None:
            raise KeyboardInterrupt(f"second {signal.Signals(signum).name}: stopping now")
        self.signum = signum
        if self.announce:
            print(
                f"softsole: {signal.Signals(signum).name} received: stopping after the current "
                "step, writing what was computed (send it again to stop at once)",
                file=sys.stderr,
                flush=True,
            )

    def reraise(self) -> None:
        """Raise what the signal would have done: ``KeyboardInterrupt`` for SIGINT,
        ``SystemExit(128 + signum)`` for another (nothing if none arrived)."""
        if self.signum is None:
            return
        if self.signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise SystemExit(self.exit_status)

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            for s in self.signals:
                self._old[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for s, h in self._old.items():
            signal.signal(s, h)
        self._old.clear()
