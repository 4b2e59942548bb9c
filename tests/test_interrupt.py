"""run.interrupt in this process: a signal inside shields is raised once, when the outermost one ends."""

from __future__ import annotations

import os
import signal
import time

import pytest

from cdprstiff.run import interrupt


@pytest.fixture
def installed():
    """The console script's handler for SIGINT and SIGTERM, and the test runner's back afterwards."""
    before = {sig: signal.getsignal(sig) for sig in interrupt.SIGNALS}
    interrupt.reset()
    interrupt.install()
    try:
        yield
    finally:
        for sig, handler in before.items():
            signal.signal(sig, handler)
        interrupt.reset()
        interrupt._state.installed = False


def send(sig: int) -> None:
    """Deliver ``sig`` to this process; Python runs its handler before the next bytecodes."""
    os.kill(os.getpid(), sig)
    time.sleep(0.01)


def test_unshielded_signal_raises_at_once(installed):
    with pytest.raises(interrupt.Interrupted) as info:
        send(signal.SIGTERM)
    assert (info.value.signum, info.value.exit_code) == (signal.SIGTERM, 143)
    assert interrupt.received() == signal.SIGTERM


def _nested(depth: int, ended: list) -> None:
    """``depth`` shields, one in the other; SIGINT in the innermost; notes each one's end."""
    if depth == 0:
        send(signal.SIGINT)
        return
    with interrupt.shielded():
        _nested(depth - 1, ended)
        ended.append(depth)  # this shield's block is done: an inner one ended without raising
        interrupt.check()  # inside a shield: a no-op


@pytest.mark.parametrize("depth", [1, 2, 3])
def test_nested_shields_hold_a_signal_until_the_outermost_ends(installed, depth):
    ended = []
    with pytest.raises(interrupt.Interrupted) as info:
        _nested(depth, ended)
    assert ended == list(range(1, depth + 1))  # every block ran to its end, the innermost first
    assert info.value.signum == signal.SIGINT
    assert interrupt.received() == signal.SIGINT


def _inner_shields_after_the_signal() -> None:
    with interrupt.shielded():
        send(signal.SIGINT)
        for _ in range(3):  # inner shields that come and go after the signal
            with interrupt.shielded():
                pass


def test_a_signal_held_by_the_outer_shield_is_raised_once(installed):
    with pytest.raises(interrupt.Interrupted):
        _inner_shields_after_the_signal()
    interrupt.check()  # nothing pending any more
    with interrupt.shielded():
        pass  # and a later shield raises nothing


def _signal_between(order: list) -> None:
    with interrupt.shielded():
        with interrupt.shielded():
            order.append("inner")
        send(signal.SIGTERM)
        order.append("outer")


def test_a_signal_after_the_inner_shield_is_held_by_the_outer(installed):
    order = []
    with pytest.raises(interrupt.Interrupted) as info:
        _signal_between(order)
    assert order == ["inner", "outer"]
    assert info.value.signum == signal.SIGTERM


def test_without_install_shields_defer_nothing():
    interrupt.reset()
    assert not interrupt._state.installed
    with pytest.raises(KeyboardInterrupt), interrupt.shielded():
        raise KeyboardInterrupt
    assert interrupt._state.depth == 0
