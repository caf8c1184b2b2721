"""`ste_bench/agents/README.md`'s module table names every module of the agent packages, and only those."""

from __future__ import annotations

import re
from pathlib import Path

AGENTS = Path(__file__).resolve().parents[1] / "ste_bench" / "agents"


def _listed() -> set[str]:
    table = [line for line in (AGENTS / "README.md").read_text().splitlines() if line.startswith("| `")]
    return {path for line in table for path in re.findall(r"`([\w/]+\.py)`", line.split("|")[1])}


def test_the_module_table_names_every_module_and_only_existing_ones():
    modules = {p.relative_to(AGENTS).as_posix() for p in AGENTS.rglob("*.py")
               if p.name != "__init__.py" and "__pycache__" not in p.parts}
    listed = _listed()
    assert len(modules) > 20
    assert sorted(listed - modules) == [], "listed but not there"
    assert sorted(modules - listed) == [], "there but not listed"
