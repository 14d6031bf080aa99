"""How a maglev process stops: SIGINT / SIGTERM handling with a bounded stop, for every entry point.

A lab process must end when asked, in any state, within :data:`STOP_DEADLINE_S`. Three things
made that fail before (issue 10):

* a signal handler that only sets a flag swallows every later SIGINT and SIGTERM, so a stop that
  blocks (a spin loop that no longer checks the flag, a teardown that waits) can only be SIGKILLed;
* ``rclpy.experimental.EventsExecutor`` installs its own one-shot SIGINT/SIGTERM handler (an asio
  ``signal_set``) when it is constructed: the first signal shuts the context down, every later one
  is queued to a handler that nobody waits for any more, i.e. ignored;
* interpreter finalisation after a clean ROS teardown takes 0.4-0.9 s here (and more on a loaded
  machine), which alone can exceed the deadline.

So: :class:`StopRequest` is installed before ``rclpy.init`` (with rclpy's own handlers off) and
re-asserted after an EventsExecutor is built (:func:`reassert_handlers`); the first signal sets the
flag and arms a watchdog that, if the clean stop has not finished by :data:`STOP_GRACE_S`, prints
every thread's stack (what the process was doing) and exits with status 1; a second signal exits
at once. The watchdog is faulthandler's C timer thread, which needs no GIL (a teardown stuck in C
code that holds it cannot stop it), and it is armed twice over: by the Python handler, and by a
thread woken through the signal wakeup fd, which Python's C-level handler writes even while the
main thread is blocked in C and cannot run the Python handler. After a clean teardown the process
ends with ``os._exit`` once its output is flushed: nothing of ours is left to finalise.

The last step of a node process's stop, destroying its DDS endpoints so that peers unmatch them at
once, runs in Fast DDS alone and can deadlock there (seen once in CI: ``destroy_service`` still
blocked 1.2 s after SIGINT while the peer process tore down at the same moment; eProsima/Fast-DDS
issue 6193 describes the same on simultaneous stops). By then the stop is already clean (bag
closed, report printed), so that step runs under :func:`exit_after`: a C timer that ends the
process with its real exit status when the step's budget is spent, whatever the main thread holds.
"""

from __future__ import annotations

import contextlib
import ctypes
import faulthandler
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from types import FrameType
from typing import NoReturn

#: A process asked to stop is gone within this time (wall clock, s).
STOP_DEADLINE_S = 2.0
#: The clean stop gets this long before the watchdog ends the process (s): the rest of the
#: deadline is margin for a loaded machine.
STOP_GRACE_S = 1.2
#: Longest the courtesy release of DDS endpoints may take at the end of a clean stop (s).
RELEASE_BUDGET_S = 0.5
#: Exit status of a process whose clean stop overran the grace time (faulthandler's ``_exit(1)``).
EXIT_STOP_TIMEOUT = 1
#: Exit status of a node that stopped because of a fault (peer timeout, second plant, ...).
EXIT_FAULT = 3
#: Exit status of a process that could not start because of bad input (a parameter, a file).
EXIT_BAD_INPUT = 2

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """The process-wide stop flag set by SIGINT / SIGTERM (one per process; see :func:`install`).

    ``raise_in_main``: raise ``KeyboardInterrupt`` in the main thread on the first signal (the CLI:
    a long computation unwinds through ``try/finally``), except inside :func:`flag_only` blocks.
    Node processes and ROS spin loops only set the flag, because an exception raised inside a
    callback called from the executor's C++ (or a compiled kernel) surfaces as a ``SystemError``
    instead of a clean stop; their loops look at the flag (:func:`maglev_plant.ros_spin.spin_until`).
    """

    def __init__(self, *, raise_in_main: bool = False, grace_s: float = STOP_GRACE_S,
                 label: str = "") -> None:
        self.raise_in_main = raise_in_main
        self.grace_s = grace_s
        self.label = label or os.path.basename(sys.argv[0] or "python")
        self.signum: int | None = None
        self.requested_at_s: float | None = None
        self._watchdog_armed = False
        self._watchdog_at_s = float("inf")
        self._watchdog_lock = threading.Lock()
        self._listeners: list[Callable[[], None]] = []
        self.flag_only_depth = 0

    # -- state --------------------------------------------------------------------------------
    @property
    def requested(self) -> bool:
        """A stop signal arrived."""
        return self.signum is not None

    def grace_left_s(self) -> float:
        """Seconds until the watchdog ends the process (inf while it is not armed): what a stop's
        courtesy waits (a flush to subscribers) may take without turning a clean stop into status 1."""
        return self._watchdog_at_s - time.monotonic()

    def on_stop(self, callback: Callable[[], None]) -> None:
        """Call ``callback`` (from the signal handler: keep it tiny, e.g. wake an executor)."""
        self._listeners.append(callback)

    def remove_on_stop(self, callback: Callable[[], None]) -> None:
        """Undo :meth:`on_stop` (nothing if ``callback`` is not registered)."""
        if callback in self._listeners:
            self._listeners.remove(callback)

    # -- the handler ---------------------------------------------------------------------------
    def handle(self, signum: int, _frame: FrameType | None = None) -> None:
        if self.signum is not None:  # a second signal: the user means it
            _write_stderr(f"{self.label}: second {signal.Signals(signum).name}, exiting now\n")
            os._exit(128 + signum)
        self.signum = signum
        self.requested_at_s = time.monotonic()
        self.arm_watchdog()
        for callback in self._listeners:
            callback()
        if self.raise_in_main and self.flag_only_depth == 0:
            raise KeyboardInterrupt

    def arm_watchdog(self) -> None:
        """Exit hard, with every thread's stack on stderr, if still alive ``grace_s`` from now (idempotent)."""
        with self._watchdog_lock:
            if self._watchdog_armed:
                return
            self._watchdog_armed = True
            self._watchdog_at_s = time.monotonic() + self.grace_s
        # faulthandler's timer runs in a C thread: no GIL needed to dump and _exit.
        # (sys.__stderr__ is None without a stderr: faulthandler then takes sys.stderr; typeshed omits None)
        faulthandler.dump_traceback_later(self.grace_s, exit=True, file=sys.__stderr__)  # type: ignore[arg-type]

    def watch_wakeup_fd(self) -> None:
        """Arm the watchdog from a thread as soon as a signal arrives, even if the main thread is
        stuck in C code and never runs the Python handler (main thread only; once)."""
        reader, writer = os.pipe()
        os.set_blocking(writer, False)
        signal.set_wakeup_fd(writer, warn_on_full_buffer=False)

        def wait_for_signal() -> None:
            if os.read(reader, 1):  # any stop signal (the Python handler may not get to run)
                self.arm_watchdog()

        threading.Thread(target=wait_for_signal, name="stop-wakeup", daemon=True).start()

    def exit_code(self, default: int = 0) -> int:
        """0 after a requested stop (that is a clean end), else ``default``."""
        return 0 if self.requested else default


_current: StopRequest | None = None


def install(*, raise_in_main: bool = False, label: str = "") -> StopRequest:
    """Install the process's SIGINT / SIGTERM handler (main thread only; idempotent)."""
    global _current
    if _current is None:
        _current = StopRequest(raise_in_main=raise_in_main, label=label)
        if threading.current_thread() is threading.main_thread():
            _current.watch_wakeup_fd()
    reassert_handlers()
    return _current


def current() -> StopRequest | None:
    """The installed stop request, if any."""
    return _current


@contextlib.contextmanager
def flag_only() -> Iterator[StopRequest | None]:
    """Inside: a stop signal only sets the flag (around ROS spinning in a CLI process); the spin
    loops return, the code inside cleans up and returns what it has, and the caller looks at
    :attr:`StopRequest.requested`."""
    stop = _current
    if stop is None:
        yield None
        return
    stop.flag_only_depth += 1
    try:
        yield stop
    finally:
        stop.flag_only_depth -= 1


def reassert_handlers() -> None:
    """Put our handler back on SIGINT / SIGTERM (call after building an EventsExecutor, whose
    constructor installs its own). No-op outside the main thread or before :func:`install`."""
    if _current is None or threading.current_thread() is not threading.main_thread():
        return
    for signum in STOP_SIGNALS:
        signal.signal(signum, _current.handle)


def exit_now(code: int) -> NoReturn:
    """End the process with ``code`` after flushing our output, skipping interpreter finalisation."""
    _flush_streams()
    os._exit(code)


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


class _Itimerspec(ctypes.Structure):
    _fields_ = [("it_interval", _Timespec), ("it_value", _Timespec)]


class _Sigevent(ctypes.Structure):
    """glibc's ``struct sigevent`` (64 bytes) with its SIGEV_THREAD members."""

    _fields_ = [("sigev_value", ctypes.c_void_p), ("sigev_signo", ctypes.c_int), ("sigev_notify", ctypes.c_int),
                ("sigev_notify_function", ctypes.c_void_p), ("sigev_notify_attributes", ctypes.c_void_p),
                ("_pad", ctypes.c_int * 8)]


_SIGEV_THREAD = 2
_CLOCK_MONOTONIC = 1
_exit_timers: list[ctypes.c_void_p] = []  # keep the timer ids alive with the process


def exit_after(delay_s: float, code: int) -> bool:
    """End the process with status ``code`` ``delay_s`` from now, even if the main thread is then
    stuck in C code holding the GIL; False where this is unavailable (not glibc/Linux).

    A POSIX timer with SIGEV_THREAD: on expiry glibc starts a thread that calls ``_exit`` with the
    timer's value as its argument (``union sigval`` is passed like an int in the first argument
    register on x86-64 and aarch64). No Python, no GIL, no code of ours runs in that thread.
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        event = _Sigevent(sigev_value=code, sigev_notify=_SIGEV_THREAD,
                          sigev_notify_function=ctypes.cast(libc._exit, ctypes.c_void_p).value)
        timer = ctypes.c_void_p()
        if libc.timer_create(_CLOCK_MONOTONIC, ctypes.byref(event), ctypes.byref(timer)) != 0:
            return False
        seconds = max(delay_s, 1e-3)
        spec = _Itimerspec(it_value=_Timespec(int(seconds), int((seconds % 1.0) * 1e9)))
        if libc.timer_settime(timer, 0, ctypes.byref(spec), None) != 0:
            return False
    except (AttributeError, OSError):
        return False
    _exit_timers.append(timer)
    return True


def finish(code: int, release: Callable[[], None], *, budget_s: float = RELEASE_BUDGET_S) -> NoReturn:
    """The end of a clean stop: flush our output, then run ``release`` (destroy DDS endpoints) for at
    most ``budget_s`` and exit with ``code`` either way. The stop watchdog, which would end the process
    with :data:`EXIT_STOP_TIMEOUT`, is disarmed first: what is left cannot lose anything of ours."""
    _flush_streams()
    if exit_after(budget_s, code):
        faulthandler.cancel_dump_traceback_later()
    release()
    exit_now(code)


def _flush_streams() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass


def _write_stderr(text: str) -> None:
    try:
        os.write(2, text.encode())
    except OSError:
        pass
