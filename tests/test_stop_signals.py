"""StopSignals: SIGINT / SIGTERM become a stop request, a second one stops at once."""

import os
import signal

import pytest

from cosim.stop_signals import StopSignals


def test_stop_signals_turn_sigint_into_a_request_then_a_keyboard_interrupt():
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with StopSignals(announce=False) as stop:
        assert not stop() and stop.exit_status is None
        os.kill(os.getpid(), signal.SIGTERM)
        assert stop() and stop.exit_status == 143 and stop.name == "SIGTERM"
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before  # restored
    with pytest.raises(SystemExit) as info:
        stop.reraise()
    assert info.value.code == 143
