"""Smoke checkpoints trained once per test run and shared by every test that needs one.

``smoke_checkpoint(tmp_path_factory, "cig_rl")`` trains the named learned planner (a registered name or
a "pkg.mod:Class" path) on env1 under the ``smoke`` profile through its own ``learn`` the first time it
is asked for, and returns the training folder every later time.  Under pytest-xdist the workers share
one folder per planner (the run's common base temp, a file lock, a ``DONE`` marker), so each smoke
checkpoint is trained once per run, not once per worker.  Tests read the folder and never change it
(one that needs a changed copy makes one).  Importable without torch (the training itself needs it).
"""

from __future__ import annotations

import os
from pathlib import Path

_TRAINED: dict[str, Path] = {}


def _shared_root(tmp_path_factory) -> Path:
    """The base temp of the whole run: under xdist each worker's is ``<run>/popen-gwN``."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def smoke_checkpoint(tmp_path_factory, name: str) -> Path:
    """The training folder of ``name`` trained with the ``smoke`` profile, seed 0, on env1."""
    if name not in _TRAINED:
        from filelock import FileLock  # a dependency of torch, which the training needs anyway

        from ste_bench.registry import planner_class

        out = _shared_root(tmp_path_factory) / ("smoke_" + name.replace(":", "_").replace(".", "_"))
        with FileLock(str(out) + ".lock"):
            done = out / "DONE"
            if done.is_file():
                folder = Path(done.read_text())
            else:
                out.mkdir(exist_ok=True)
                # One torch thread, as ``ste-bench train`` trains: tests/conftest.py sets it for the session.
                folder = planner_class(name)().learn("env1", "smoke", out, seed=0, progress=False)
                done.write_text(str(folder))
        _TRAINED[name] = folder
    return _TRAINED[name]
