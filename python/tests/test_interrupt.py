"""Ctrl-C and other interrupts (issue 32): ``qpdw.train`` and ``qpdw.sweep`` stop
between episodes on SIGINT, and a ``KeyboardInterrupt`` raised while an argument is
read comes back as itself, not as a ``ValueError``."""

import os
import signal
import subprocess
import sys
import textwrap

import pytest

import qpdw

#: A run of minutes (100 000 episodes of one seed, 2–4 ms each): one that ends within
#: the timeout below was stopped, not finished.
LONG_RUN = "seeds=[0], episodes=100_000"


def _interrupted(call: str):
    """Runs ``call`` in a fresh interpreter, sends it SIGINT once it is training, and
    returns the process's status and stderr."""
    script = textwrap.dedent(
        f"""
        import signal, sys, qpdw
        # Python's own Ctrl-C handler, whatever the parent left: a shell that runs the
        # tests as a background job starts them with SIGINT ignored, which the child
        # would inherit (and then rightly not stop).
        signal.signal(signal.SIGINT, signal.default_int_handler)
        print("started", flush=True)
        try:
            {call}
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(3)
        sys.exit(0)
        """
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "started"
    # Let the native call begin training before the signal.
    try:
        proc.wait(timeout=1.0)
    except subprocess.TimeoutExpired:
        pass
    assert proc.poll() is None, proc.stderr.read()
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail("SIGINT did not stop the run")
    return proc.returncode, out, err


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a child process")
@pytest.mark.parametrize(
    "call",
    [
        f"qpdw.train('stable', {LONG_RUN})",
        f"qpdw.train('paper', {LONG_RUN}, threads=1)",
        f"qpdw.sweep(['paper', 'stable'], {LONG_RUN})",
    ],
)
def test_ctrl_c_stops_training_with_keyboard_interrupt(call):
    code, out, err = _interrupted(call)
    assert code == 3, err
    assert "interrupted" in out


def _seeds_then_interrupt():
    yield 0
    raise KeyboardInterrupt


class _FloatInterrupts(int):
    """An int whose conversion to float is interrupted (Ctrl-C inside ``__float__``)."""

    def __float__(self):
        raise KeyboardInterrupt


class _IterInterrupts:
    """An action whose iteration is interrupted."""

    def __iter__(self):
        raise KeyboardInterrupt


class _IndexInterrupts:
    """A seed whose ``__index__`` is interrupted."""

    def __index__(self):
        raise KeyboardInterrupt


@pytest.mark.parametrize(
    "call",
    [
        lambda: qpdw.train("paper", seeds=_seeds_then_interrupt(), episodes=2),
        lambda: qpdw.train("paper", seeds=[_IndexInterrupts()], episodes=2),
        lambda: qpdw.sweep(["paper"], seeds=_seeds_then_interrupt(), episodes=2),
        lambda: qpdw.simulate(0.5, 1.2, tau=[_FloatInterrupts(1), 0.2, 0.9, 0.5]),
    ],
)
def test_keyboard_interrupt_while_reading_an_argument_passes_through(call):
    with pytest.raises(KeyboardInterrupt):
        call()


@pytest.mark.parametrize("action", [_IterInterrupts(), [_FloatInterrupts(1), 0.0, 0.0, 0.0]])
def test_keyboard_interrupt_in_an_action_passes_through(action):
    env = qpdw.KneeWalkerEnv()
    env.reset(seed=0)
    with pytest.raises(KeyboardInterrupt):
        env.step(action)


def test_an_ordinary_exception_while_reading_is_still_a_value_error():
    def seeds():
        yield 0
        raise RuntimeError("broken generator")

    with pytest.raises(ValueError, match="seeds"):
        qpdw.train("paper", seeds=seeds(), episodes=2)
