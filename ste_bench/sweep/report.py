"""What a finished sweep says: the one-line summary, each failed cell's reason, and the exit code."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .run import SweepResult


def report(result: SweepResult, echo: Callable[[str], None]) -> None:
    units = result.units
    n_unav = sum(u.status == "unavailable" for u in units)
    n_ok = sum(u.status in ("done", "planned") for u in units)
    echo(f"sweep done: {result.trained} trained, {result.evaluated} evaluated, {n_ok} cells up to date, "
         f"{n_unav} not available here, {len(result.failures)} failed")
    for u in result.failures:
        echo(f"  FAILED {u.name()}: {u.message}")


def exit_code(result: SweepResult) -> int:
    return 1 if result.failures else 0
