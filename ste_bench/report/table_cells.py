"""The cells a table fills: ``filled_cells`` reads the filled cells of a table's Markdown, and
``lost_cells`` lists each filled cell of the tables a run would replace that the new ones leave empty
(``LostCell``), the guard `make tables` applies before it writes.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from .table_render import MISSING
from .table_rows import FILES


def _md_row(line: str) -> list[str]:
    """The cells of one Markdown table row (``|`` escaped as ``\\|`` inside a cell)."""
    body = line.strip()
    body = body[1:] if body.startswith("|") else body
    body = body[:-1] if body.endswith("|") and not body.endswith("\\|") else body
    return [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", body)]


def filled_cells(md: str) -> dict[tuple[str, str], str]:
    """(row label, column title) -> text of every filled cell of a table's Markdown (its first table,
    the one under ``| Method |``): a cell that is neither blank nor ``MISSING``.  A label met again
    (in another section) is told apart by `` (2)``, `` (3)``...; a file without a table has none."""
    lines = md.splitlines()
    start = next((i for i, x in enumerate(lines) if x.startswith("| Method |")), None)
    if start is None:
        return {}
    header = _md_row(lines[start])
    cells: dict[tuple[str, str], str] = {}
    seen: dict[str, int] = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        parts = _md_row(line)
        label = parts[0]
        seen[label] = seen.get(label, 0) + 1
        if seen[label] > 1:
            label = f"{label} ({seen[label]})"
        for col, text in zip(header[1:], parts[1:], strict=False):
            if text and text != MISSING:
                cells[(label, col)] = text
    return cells


@dataclass(frozen=True)
class LostCell:
    """A cell filled in the table a run replaces and not in the new one."""

    file: str
    row: str
    column: str
    was: str

    def __str__(self) -> str:
        return f"{self.file}: row {self.row!r}, column {self.column!r} (was {self.was!r})"


def lost_cells(out: Path, texts: dict[str, str]) -> tuple[list[LostCell], list[str]]:
    """(every filled cell of the tables in ``out`` that ``texts`` would not fill, the files whose new
    version has fewer filled cells than the one there now)."""
    lost, fewer = [], []
    for stem in FILES:
        name = f"{stem}.md"
        old_path = out / name
        if not old_path.is_file():
            continue
        try:
            old = filled_cells(old_path.read_text(encoding="utf-8"))
        except UnicodeDecodeError:
            old = {}
        new = filled_cells(texts[name])
        lost += [LostCell(name, row, col, text) for (row, col), text in old.items() if (row, col) not in new]
        if len(new) < len(old):
            fewer.append(f"{name} ({len(old)} -> {len(new)} filled cells)")
    return lost, fewer
