"""The paper's numbers that the tables print beside ours: ``load_paper`` reads
``paper_tables/paper_numbers.toml`` and ``check_paper`` checks its shape (``_PAPER_ROWS``: per table,
its rows and metrics); ``TablesError`` is the one-line refusal of `make tables`.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

from ..config_values import toml_kind as _kind
from .table_rows import ABLATIONS, ETAS, PAPER_PLANNERS, REAL_ENVS, SIM_ENVS, _fmt_g


class TablesError(ValueError):
    """`make tables` cannot run as asked (no results, a bad results folder, a table that would lose cells,
    the paper's numbers unreadable); one line naming the fix.  Nothing is written when it is raised."""


#: What ``paper_numbers.toml`` may hold: per table, its rows (per env for Tables III-V; per planner, then
#: per real env, for Table VI) and each row's metrics.
_PAPER_ROWS = {
    "table3": (SIM_ENVS, tuple(k for k, _ in PAPER_PLANNERS), ("sr", "mtd")),
    "table4": (SIM_ENVS, tuple(v for v, _ in ABLATIONS if v != "default") + ("cig_rl",), ("sr", "mtd")),
    "table5": (SIM_ENVS, tuple(f"eta_{_fmt_g(e)}" for e in ETAS), ("sr", "mtd")),
    "table6": (("infotaxis", "mvg_rddpg", "cig_rl"), REAL_ENVS, ("sr", "sn", "ct_ms")),
}


def check_paper(data: dict, where: str) -> dict:
    """``data`` (the parsed TOML) when it has the shape of ``paper_numbers.toml`` (``_PAPER_ROWS``: every
    table, known keys only, finite numbers); else ``TablesError`` naming the first bad key."""
    fix = "restore it with `git checkout paper_tables/paper_numbers.toml` or fix that key"
    if not data:
        raise TablesError(f"{where} holds no numbers (an empty file); it must have {', '.join(_PAPER_ROWS)}; "
                          "restore it with `git checkout paper_tables/paper_numbers.toml`")
    unknown = sorted(set(data) - set(_PAPER_ROWS))
    if unknown:
        raise TablesError(f"{where}: unknown table {unknown[0]!r}; choose from {', '.join(_PAPER_ROWS)}; {fix}")
    missing = [t for t in _PAPER_ROWS if t not in data]
    if missing:
        raise TablesError(f"{where} lacks [{missing[0]}]; {fix}")
    for table, (outer, inner, metrics) in _PAPER_ROWS.items():
        levels = ((table, data[table], outer),)
        for key, value, allowed in levels:
            if not isinstance(value, dict):
                raise TablesError(f"{where}: {key} must be a table, got {_kind(value)}; {fix}")
            for k, v in value.items():
                if k not in allowed:
                    raise TablesError(f"{where}: {key}.{k} is not a key of {table}; choose from "
                                      f"{', '.join(allowed)}; {fix}")
                if not isinstance(v, dict):
                    raise TablesError(f"{where}: {key}.{k} must be a table, got {_kind(v)}; {fix}")
                for r, row in v.items():
                    if r not in inner:
                        raise TablesError(f"{where}: {key}.{k}.{r} is not a key of {table}; choose from "
                                          f"{', '.join(inner)}; {fix}")
                    if not isinstance(row, dict):
                        raise TablesError(f"{where}: {key}.{k}.{r} must be a table such as "
                                          f"{{ {metrics[0]} = 90.0 }}, got {_kind(row)}; {fix}")
                    for m, x in row.items():
                        if m not in metrics:
                            raise TablesError(f"{where}: {key}.{k}.{r}.{m} is not a metric of {table}; choose "
                                              f"from {', '.join(metrics)}; {fix}")
                        if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
                            raise TablesError(f"{where}: {key}.{k}.{r}.{m} = {x!r} must be a finite number; "
                                              f"{fix}")
    return data


def load_paper(path: str | Path) -> dict:
    """The paper's numbers (``paper_tables/paper_numbers.toml``), checked (``check_paper``)."""
    p = Path(path)
    try:
        text = p.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise TablesError(f"{p} not found: give the paper's numbers with --paper FILE") from None
    except IsADirectoryError:
        raise TablesError(f"{p} is a folder: give the paper's numbers file with --paper FILE") from None
    except UnicodeDecodeError:
        raise TablesError(f"{p} is not a text file: give the paper's numbers (TOML) with --paper FILE") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise TablesError(f"{p} is not valid TOML ({err})") from None
    return check_paper(data, str(p))
