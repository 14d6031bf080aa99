"""``process.exit_after`` and ``process.finish``: a stop ends with its real status even when the
main thread is stuck in C code that holds the GIL (as a Fast DDS deadlock in ``destroy_service`` does)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import time

import pytest

# A call that blocks while holding the GIL: libc's sleep through ctypes.PyDLL (which keeps the GIL).
STUCK = "import ctypes; ctypes.PyDLL(None).sleep(30)"


def _run(body: str) -> tuple[int, float, str]:
    started = time.monotonic()
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(body)], capture_output=True, text=True, timeout=60)
    return done.returncode, time.monotonic() - started, done.stdout


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="POSIX timers with SIGEV_THREAD (glibc)")
@pytest.mark.parametrize("code", [0, 3])
def test_exit_after_ends_a_process_stuck_with_the_gil(code: int) -> None:
    status, seconds, _ = _run(f"""
        from maglev_plant import process
        assert process.exit_after(0.3, {code})
        {STUCK}
    """)
    assert status == code
    assert seconds < 10, "ended by the timer, not by the 30 s sleep"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="POSIX timers with SIGEV_THREAD (glibc)")
def test_finish_keeps_the_status_and_the_output_when_release_hangs() -> None:
    # The stop watchdog (exit 1 with stacks) is armed, as after a signal; a release stuck in C code
    # must still end with the stop's own status and what was printed before it.
    status, seconds, out = _run(f"""
        import sys
        from maglev_plant import process
        stop = process.install(label="t")
        stop.grace_s = 0.2
        stop.arm_watchdog()
        print('{{"report": 1}}')
        def release():
            {STUCK}
        process.finish(0, release, budget_s=0.6)  # past the watchdog: it must be disarmed
    """)
    assert (status, out.strip()) == (0, '{"report": 1}')
    assert seconds < 10


def test_finish_exits_at_once_when_release_returns() -> None:
    status, _, out = _run("""
        from maglev_plant import process
        process.finish(4, lambda: print("released"), budget_s=30.0)
    """)
    assert (status, out.strip()) == (4, "released")
