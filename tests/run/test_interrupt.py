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


def test_check_raises_a_pending_signal_outside_a_shield_only(installed):
    with interrupt.shielded():
        send(signal.SIGTERM)
        interrupt.check()  # inside: held
        interrupt._state.depth -= 1  # as if the shield had ended without raising (check's own case)
        try:
            with pytest.raises(interrupt.Interrupted) as info:
                interrupt.check()
        finally:
            interrupt._state.depth += 1
    assert info.value.signum == signal.SIGTERM
    interrupt.check()  # raised once: nothing pending


def test_absorbed_signals_are_noted_not_raised_and_release_forgets_them(installed):
    interrupt.absorb()
    send(signal.SIGINT)
    with interrupt.shielded():
        send(signal.SIGTERM)
    interrupt.check()
    assert interrupt.received() == signal.SIGINT  # the first one, noted
    assert interrupt.signal_name() == "SIGINT"
    interrupt.release()
    interrupt.check()  # the absorbed signal came too late: not raised after release either
    with pytest.raises(interrupt.Interrupted):
        send(signal.SIGTERM)  # released: signals raise again


def test_reset_forgets_every_signal(installed):
    with pytest.raises(interrupt.Interrupted):
        send(signal.SIGINT)
    assert interrupt.received() == signal.SIGINT
    interrupt.reset()
    assert (interrupt.received(), interrupt.signal_name()) == (None, "")
    with pytest.raises(interrupt.Interrupted):  # a new first signal raises again at once
        send(signal.SIGTERM)
    assert interrupt.received() == signal.SIGTERM


def test_a_second_signal_soon_is_noted_and_a_late_one_ends_the_process(tmp_path):
    import subprocess
    import sys

    script = tmp_path / "hard.py"
    script.write_text(
        "import os, signal, sys, time\n"
        "from cdprstiff.run import interrupt\n"
        "interrupt.HARD_EXIT_AFTER = 0.3\n"
        "interrupt.install()\n"
        "try:\n"
        "    os.kill(os.getpid(), signal.SIGINT); time.sleep(0.05)\n"
        "except interrupt.Interrupted:\n"
        "    print('raised', flush=True)\n"
        "os.kill(os.getpid(), signal.SIGINT); time.sleep(0.05)\n"  # soon after the first: only noted
        "print('noted', flush=True)\n"
        "time.sleep(0.5)\n"
        "os.kill(os.getpid(), signal.SIGTERM); time.sleep(2)\n"  # late: the process ends at once
        "print('not reached', flush=True)\n"
    )
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60)
    assert run.stdout.split() == ["raised", "noted"], run
    assert run.returncode == 128 + signal.SIGTERM, run
    assert "interrupted again: stopping at once" in run.stderr


def test_the_interrupt_and_its_documented_constants():
    # README (Ctrl-C and SIGTERM): a second signal more than 3 s after the first ends the process at once
    assert interrupt.HARD_EXIT_AFTER == 3.0
    plain = interrupt.Interrupted()
    assert (plain.signum, plain.note, plain.resumable, plain.exit_code) == (signal.SIGINT, "", False, 130)
    assert isinstance(plain, KeyboardInterrupt)
    assert str(plain) == "SIGINT"
    term = interrupt.Interrupted(signal.SIGTERM, "kept", resumable=True)
    assert (term.exit_code, term.note, term.resumable, str(term)) == (143, "kept", True, "SIGTERM")
