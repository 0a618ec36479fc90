"""Stop requests for long runs: a deferred Ctrl-C and a time budget.

The engine's loops (every Newton iteration, every path step, every sweep
point, every case of a validation) call :func:`check` at points where
stopping loses nothing. Two things make it stop there:

* an interrupt, while :func:`deferred_interrupt` is active (the command line
  holds it for the whole command; :func:`samara_nlp.sweep` holds it too):
  the first Ctrl-C only sets a flag, so a CasADi evaluation or a file being
  written is never cut in half; :func:`check` then raises
  ``KeyboardInterrupt`` and loops that have something to keep (a traced
  branch, a sweep's rows) return it. A second Ctrl-C interrupts at once.
  Without the context, Ctrl-C is Python's own ``KeyboardInterrupt``.
* a time budget (:func:`time_budget`, e.g. a case's ``numerics:
  time_budget``): past its deadline :func:`check` raises
  :class:`TimeBudgetExceeded`, which the solve chain turns into an
  unconverged result that says so.
"""
from __future__ import annotations

import time
from contextlib import contextmanager

_STATE = {"flag": False, "seen": False, "depth": 0, "deadlines": []}


class TimeBudgetExceeded(Exception):
    """The time budget of a solve (or another bounded run) is used up."""

    def __init__(self, seconds: float, what: str = "the run"):
        self.seconds, self.what = seconds, what
        super().__init__(f"the time budget of {seconds:g} s for {what} is used up")


def requested() -> bool:
    """True once Ctrl-C was pressed inside :func:`deferred_interrupt`."""
    return _STATE["flag"]


def consume():
    """A loop that has stopped for the interrupt and keeps its results takes the request,
    so the short work that follows (a re-check, a report) runs; :func:`interrupted` still
    says it happened."""
    if _STATE["flag"]:
        _STATE["flag"] = False
        _STATE["seen"] = True


def interrupted() -> bool:
    """True when Ctrl-C was pressed in this :func:`deferred_interrupt`, taken or not."""
    return _STATE["flag"] or _STATE["seen"]


def request():
    """Ask the running loops to stop at their next check (what the first Ctrl-C does)."""
    _STATE["flag"] = True


def check():
    """Raise ``KeyboardInterrupt`` after a deferred Ctrl-C, :class:`TimeBudgetExceeded` past a deadline."""
    if _STATE["flag"]:
        raise KeyboardInterrupt
    dl = _STATE["deadlines"]
    if dl and time.monotonic() > dl[-1][0]:
        raise TimeBudgetExceeded(dl[-1][1], dl[-1][2])


@contextmanager
def deferred_interrupt():
    """While active, the first Ctrl-C (SIGINT, or a SIGTERM) sets the flag :func:`check` looks at; a
    second one raises ``KeyboardInterrupt`` at once. Nests; only the main thread can
    install the handler (elsewhere this does nothing)."""
    import signal
    import threading

    old = None
    outer = _STATE["depth"] > 0
    if not outer and threading.current_thread() is threading.main_thread():
        def handler(signum, frame):
            if _STATE["flag"]:
                raise KeyboardInterrupt
            _STATE["flag"] = True
        # SIGTERM (kill, a batch system's stop) as Ctrl-C: it killed the run, losing a traced branch
        old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
        _STATE["flag"] = _STATE["seen"] = False
    _STATE["depth"] += 1
    try:
        yield
    finally:
        _STATE["depth"] -= 1
        if old is not None:
            for sig, h in old.items():     # a process about to exit ignores them (:func:`final`)
                signal.signal(sig, signal.SIG_IGN if _STATE.get("final") else h)
        if _STATE["depth"] == 0:
            _STATE["flag"] = _STATE["seen"] = False


def final():
    """The process only exits after this context: the outermost :func:`deferred_interrupt` leaves SIGINT and
    SIGTERM ignored instead of restoring Python's handlers (a signal in the shutdown had killed a complete
    run: exit 143, or a KeyboardInterrupt traceback with exit 0)."""
    _STATE["final"] = True


@contextmanager
def time_budget(seconds, what: str = "the run"):
    """:func:`check` raises :class:`TimeBudgetExceeded` once ``seconds`` have passed
    (``None``: no budget). An inner budget never extends an outer one."""
    if seconds is None:
        yield
        return
    deadline = time.monotonic() + float(seconds)
    dl = _STATE["deadlines"]
    if dl and dl[-1][0] < deadline:
        entry = dl[-1]
    else:
        entry = (deadline, float(seconds), what)
    dl.append(entry)
    try:
        yield
    finally:
        dl.pop()


@contextmanager
def unbounded():
    """No deadline inside (a short report after a budget ran out must not raise again)."""
    dl = _STATE["deadlines"]
    dl.append((float("inf"), float("inf"), ""))
    try:
        yield
    finally:
        dl.pop()


def remaining() -> float | None:
    """Seconds left of the innermost time budget (None without one)."""
    dl = _STATE["deadlines"]
    return None if not dl else dl[-1][0] - time.monotonic()


__all__ = ["TimeBudgetExceeded", "check", "requested", "request", "consume", "interrupted", "deferred_interrupt", "time_budget", "unbounded",
           "remaining"]
