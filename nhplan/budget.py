"""Time budgets for work that has no deadline of its own (symbolic brackets, ODE solves).

:func:`time_budget` interrupts the work in the main thread when its time is up, by a timer
signal, and raises :class:`BudgetExceeded`. Long computations that check a deadline themselves
(the planner, the rolling-sphere steering) stop earlier and more gracefully; this is the
backstop that keeps every command within its ``--time``.

Example
-------
>>> import time
>>> try:
...     with time_budget(0.05):
...         while True:
...             time.sleep(0.01)
... except BudgetExceeded as e:
...     print("stopped:", e)
stopped: ran out of its time budget of 0.05 s
"""

from __future__ import annotations

import contextlib
import signal
import threading


class BudgetExceeded(Exception):
    """The work ran past its time budget."""


@contextlib.contextmanager
def time_budget(seconds: float | None):
    """Raise :class:`BudgetExceeded` inside the block once ``seconds`` have passed.

    A no-op for ``None``, outside the main thread or where the platform has no interval timer.
    """
    usable = (seconds is not None and hasattr(signal, "setitimer")
              and threading.current_thread() is threading.main_thread())
    if not usable:
        yield
        return

    def _alarm(signum, frame):
        raise BudgetExceeded(f"ran out of its time budget of {seconds:g} s")

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, float(seconds))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)
