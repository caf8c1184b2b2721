"""Session-wide test settings.

One BLAS/OpenMP thread per process (torch reads OMP_NUM_THREADS when it is imported): the default run
spreads test files over every core with pytest-xdist, and CLI tests start worker processes of their
own, so torch's default of one thread per core in each of them oversubscribes the machine (measured: a
smoke training took 87 s with two threads in a loaded run and 7.5 s with one).  ``ste-bench train``
trains on one thread by default too.  Set before any test module imports torch, for every test (the
smoke trainings of ``tests/drl/smoke.py`` and the recurrent tests included) and every process a test
starts.
"""

import os

import pytest

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"


def _registry_state(module) -> dict[str, dict]:
    """Every module-level dict of ``ste_bench.registry`` (the registry's entries, whatever their shape:
    today one ``_REGISTRY`` of specs), by attribute name; dunders (``__builtins__``) left out."""
    return {name: value for name, value in vars(module).items()
            if type(value) is dict and not name.startswith("__")}


@pytest.fixture(autouse=True)
def _restore_planner_registry():
    """Undo whatever a test registers: the registry's dicts are copied before the test and put back, in
    place (so every reference to them sees the restored entries), after it.  Entries are immutable
    (frozen specs or strings), so a shallow copy is a full snapshot."""
    from ste_bench import registry

    before = {name: dict(value) for name, value in _registry_state(registry).items()}
    yield
    for name, saved in before.items():
        current = getattr(registry, name, None)
        if type(current) is dict:
            current.clear()
            current.update(saved)
        else:
            setattr(registry, name, saved)
