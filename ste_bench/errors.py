"""The exceptions the CLI turns into exit codes, and the SIGTERM handler that raises one.

Their own module, free of Numba and the runner, so that ``ste-bench`` can catch them without loading
either: a command refused for a bad option answers in a fraction of a second.  The runner and the
registry raise them and re-export them under their old names.
"""

from __future__ import annotations

import signal
from contextlib import contextmanager
from pathlib import Path


class UserCodeError(ValueError):
    """Code outside ste-bench (a planner's module, ``__init__``, attributes) failed or broke a rule.

    The message names the module, the class and the exception (``TypeName: message``); the original
    exception is the ``__cause__``.  The runner raises it too for failures in a planner's methods.
    """


class PlannerError(ValueError):
    """A planner failed during an episode: ``act``/``reset`` raised, or ``act`` returned something that is
    not a finite heading.  The message names the planner's class and module, the exception and the
    scenario; the original exception is chained (``__cause__``) for ``--debug``."""


class Interrupted(Exception):
    """Ctrl-C or SIGTERM during ``evaluate``: the rows written so far are kept."""

    def __init__(self, run_dir: Path, n_new: int, n_total: int, how: str = "interrupted"):
        super().__init__(f"{how}: {n_new} new rows kept in {run_dir} ({n_total} in all); "
                         "rerun the same command to resume")
        self.run_dir, self.n_new, self.n_total, self.how = run_dir, n_new, n_total, how


class Terminated(KeyboardInterrupt):
    """Raised by the SIGTERM handler (``handle_sigterm``) so a terminated run ends like a Ctrl-C."""


@contextmanager
def handle_sigterm():
    """While inside, SIGTERM raises ``Terminated`` in the main thread (like Ctrl-C raises
    KeyboardInterrupt), so the rows written so far are counted and the manifest says so."""
    def _raise(signum, frame):
        raise Terminated()

    try:
        previous = signal.signal(signal.SIGTERM, _raise)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
