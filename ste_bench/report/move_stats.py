"""How a planner moves, from the sensing positions of its episodes: the fraction of reversing moves.

A memoryless policy that shuttles between two cells (measured: 0.58 of PC-DQN's moves, 0.13 of
``head_to_estimate``'s) finds the source and never settles the filter.  Table III carries, for every
row, the fraction of moves that reverse the move before them, measured on replays of the row's own
episodes (``scripts/move_stats.py``, which checks that each replay reproduces the committed row) and
stored in ``results/move_stats.csv`` (``MOVE_STATS_NAME``), one line per results folder with the
counts of each replayed episode, so a pooled fraction gets the same two-level bootstrap interval as
every other cell (``metrics.stratified_bootstrap_ratio``).

A move reverses the one before when the angle between the two displacements exceeds
``REVERSAL_DEG`` (150 degrees): for 8 headings only the opposite heading counts, for continuous
headings a turn within 30 degrees of a full reversal.  A move of zero length (clipped against the
edge, or refused) is no move and pairs with nothing.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: The turn (degrees) beyond which a move counts as reversing the previous one.
REVERSAL_DEG = 150.0
#: The file under the results root that holds one line per results folder.
MOVE_STATS_NAME = "move_stats.csv"
COLUMNS = ("folder", "csv_sha256", "scenario_ids", "pairs", "reversals")


def reversal_counts(positions: np.ndarray) -> tuple[int, int]:
    """(reversing pairs, pairs) of consecutive moves along ``positions`` ((T + 1, 2), m).

    Moves of (numerically) zero length are dropped first; each remaining consecutive pair (d_t-1,
    d_t) counts as reversing when cos(angle) < cos(REVERSAL_DEG)."""
    d = np.diff(np.asarray(positions, dtype=np.float64).reshape(-1, 2), axis=0)
    norms = np.hypot(d[:, 0], d[:, 1])
    d, norms = d[norms > 1e-9], norms[norms > 1e-9]
    if len(d) < 2:
        return 0, 0
    cos = np.einsum("ij,ij->i", d[1:], d[:-1]) / (norms[1:] * norms[:-1])
    return int(np.sum(cos < math.cos(math.radians(REVERSAL_DEG)))), len(cos)


@dataclass(frozen=True)
class MoveStats:
    """One results folder's line: per replayed episode (``scenario_ids``), its ``pairs`` of consecutive
    moves and the ``reversals`` among them; ``csv_sha256`` of the rows they were measured on (a line
    for other rows is stale and not used)."""

    folder: str
    csv_sha256: str
    scenario_ids: tuple[int, ...]
    pairs: tuple[int, ...]
    reversals: tuple[int, ...]

    @property
    def fraction(self) -> float:
        total = sum(self.pairs)
        return sum(self.reversals) / total if total else float("nan")


def _ints(text: str) -> tuple[int, ...]:
    return tuple(int(v) for v in text.split()) if text.strip() else ()


def read_move_stats(root: str | Path) -> dict[str, MoveStats]:
    """The lines of ``root/move_stats.csv`` by folder (relative to ``root``); {} when there is none.

    Raises:
        ValueError: the file does not have the columns ``COLUMNS`` or a line does not parse (one line
            naming the file: rerun scripts/move_stats.py to rewrite it).
    """
    path = Path(root) / MOVE_STATS_NAME
    if not path.is_file():
        return {}
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        if tuple(reader.fieldnames or ()) != COLUMNS:
            raise ValueError(f"{path}: columns {reader.fieldnames} are not {list(COLUMNS)}; rerun "
                             "scripts/move_stats.py to rewrite it")
        out = {}
        for n, line in enumerate(reader, start=2):
            try:
                stats = MoveStats(line["folder"], line["csv_sha256"], _ints(line["scenario_ids"]),
                                  _ints(line["pairs"]), _ints(line["reversals"]))
                if not len(stats.scenario_ids) == len(stats.pairs) == len(stats.reversals):
                    raise ValueError
                out[line["folder"]] = stats
            except (TypeError, ValueError):
                raise ValueError(f"{path}:{n}: a line that does not parse ({dict(line)}); rerun "
                                 "scripts/move_stats.py to rewrite it") from None
    return out


def move_stats_text(stats: dict[str, MoveStats]) -> str:
    """The text of a ``move_stats.csv`` holding ``stats`` (by folder), sorted by folder."""
    out = io.StringIO()
    w = csv.writer(out)
    w.writerow(COLUMNS)
    for key in sorted(stats):
        s = stats[key]
        w.writerow([s.folder, s.csv_sha256, *(" ".join(map(str, v)) for v in (s.scenario_ids, s.pairs, s.reversals))])
    return out.getvalue()


def write_move_stats(root: str | Path, stats: dict[str, MoveStats]) -> Path:
    """Write ``stats`` (by folder) to ``root/move_stats.csv``, sorted by folder, atomically."""
    path = Path(root) / MOVE_STATS_NAME
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", newline="") as fh:
        fh.write(move_stats_text(stats))
    tmp.replace(path)
    return path


__all__ = ["COLUMNS", "MOVE_STATS_NAME", "REVERSAL_DEG", "MoveStats", "move_stats_text", "read_move_stats",
           "reversal_counts", "write_move_stats"]
