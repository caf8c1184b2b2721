"""One writer at a time: an exclusive lock on a file, refused at once when another process holds it.

filelock's Unix lock is an ``flock`` on the lock file: the kernel releases it when the holding process
ends, however it ends (kill -9 included), so there is never a stale lock to clean up, and the lock file
itself is left in place (removing it on release would let two processes lock two different files).
``records.results_lock`` holds a results folder this way; ``training.train`` a training folder and
``sweep.run_sweep`` a sweep (``exclusive``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def exclusive(lock_path: str | Path, refused: Callable[[], Exception]) -> Iterator[None]:
    """Hold an exclusive lock on ``lock_path`` for the duration.

    Raises:
        the exception ``refused()`` returns: another process (or another open of the file in this one)
            holds the lock; nothing was changed.
        OSError: the lock file cannot be created (read-only folder, full disk).
    """
    from filelock import FileLock, Timeout

    lock = FileLock(Path(lock_path), timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise refused() from None
    try:
        yield
    finally:
        lock.release()


__all__ = ["exclusive"]
