"""pytest-benchmark suites: every kernel against its NumPy twin IN THE SAME RUN (ratios, not absolutes:
the machines are shared and noisy).  Kept out of the default test run (pytest testpaths = ["tests"]).

Run: ``make bench`` (= ``NUMBA_NUM_THREADS=1 pytest benchmarks -n 0 --benchmark-only``; ``-n 0``
because the default options spread tests over every core with pytest-xdist, under which
pytest-benchmark does not time).

Convention for adding a benchmark (any file ``benchmarks/test_bench_*.py``):

* one pytest-benchmark ``group`` per operation, named "<op>" (``benchmark.group = "concentration"`` or
  ``@pytest.mark.benchmark(group="concentration")``);
* inside the group, the implementations are parametrised ids: the benchmark name ends with
  ``[numpy]`` for the NumPy twin and ``[numba]`` (or ``[numba-<variant>]``) for the fast kernels; as
  the last of several ids (``[infotaxis-numpy]``, ``[infotaxis-numba-table]``) works too;
* the target goes into ``benchmark.extra_info``: ``"target_ratio"`` (min numpy/numba median ratio)
  and/or ``"target_max_s"`` (max numba median, seconds); or into ``TARGETS`` below by group name;
* a cost bound against another operation of the same run: ``extra_info["relative_to"] = "<group>"``
  and ``extra_info["target_max_relative"] = x`` on the "[numba]" benchmark (its median at most x
  times that group's "[numba]" median); these get a second table.

At the end of the session this conftest prints a compact markdown table
``operation | numpy median | numba median | ratio | target | met`` (one row per non-numpy variant)
and writes it to ``benchmarks/last_run.md``.
"""

from __future__ import annotations

import os
import platform
import re
from pathlib import Path

# Single thread, set before numba is imported by any benchmark module.
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import pytest  # noqa: E402

#: Targets per group when the benchmark does not set them in extra_info: (min ratio, max seconds).
TARGETS: dict[str, tuple[float | None, float | None]] = {
    "concentration": (4.0, None),
    "weight update": (3.0, None),
    "resample + MH move, T=300": (5.0, 3e-3),
    "filter-only episode step": (None, 40e-6),
    "infotaxis decision": (10.0, 1e-3),
    "entrotaxis decision": (10.0, 1e-3),
}

# The implementation is the last parametrised id: "...[numpy]", "...[numba-table]", "...[x-numba]".
_IMPL = re.compile(r"[\[-](numpy|numba(?:-[^\]]*)?)\]$")
LAST_RUN = Path(__file__).with_name("last_run.md")


def _fmt_time(s: float | None) -> str:
    if s is None:
        return "-"
    if s < 1e-3:
        return f"{s * 1e6:.1f} us"
    return f"{s * 1e3:.2f} ms"


def _target(bench_list, group):
    ratio, max_s = TARGETS.get(group, (None, None))
    for b in bench_list:
        ratio = b.extra_info.get("target_ratio", ratio)
        max_s = b.extra_info.get("target_max_s", max_s)
    return ratio, max_s


def summary_table(benchmarks) -> str:
    """Markdown table over pytest-benchmark ``Metadata`` objects, grouped by ``group``."""
    groups: dict[str, dict[str, float]] = {}
    raw: dict[str, list] = {}
    for b in benchmarks:
        if not b:  # skipped / not run
            continue
        m = _IMPL.search(b.name)
        impl = m.group(1) if m else b.name
        group = b.group or b.name
        groups.setdefault(group, {})[impl] = b.stats.median
        raw.setdefault(group, []).append(b)
    lines = ["| operation | numpy median | numba median | ratio | target | met |",
             "|---|---|---|---|---|---|"]
    for group, impls in groups.items():
        ratio_t, max_t = _target(raw[group], group)
        t_np = impls.get("numpy")
        target = ", ".join(x for x in (f">= {ratio_t:g}x" if ratio_t else "",
                                       f"<= {_fmt_time(max_t)}" if max_t else "") if x) or "-"
        for impl, t in impls.items():
            if impl == "numpy":
                continue
            ratio = t_np / t if t_np else None
            ok = (ratio_t is None or (ratio is not None and ratio >= ratio_t)) and (max_t is None or t <= max_t)
            name = group if impl == "numba" else f"{group} [{impl}]"
            lines.append(f"| {name} | {_fmt_time(t_np)} | {_fmt_time(t)} | "
                         f"{f'{ratio:.1f}x' if ratio else '-'} | {target} | {'yes' if ok else 'NO'} |")
    relative = _relative_table(groups, raw)
    return "\n".join(lines) + (("\n\n" + relative) if relative else "")


def _relative_table(groups: dict, raw: dict) -> str:
    """The ``relative_to`` bounds: each "[numba]" median against another group's "[numba]" median."""
    lines = ["| operation | numba median | relative to | its median | ratio | target | met |",
             "|---|---|---|---|---|---|---|"]
    for group, bench_list in raw.items():
        for b in bench_list:
            other, bound = b.extra_info.get("relative_to"), b.extra_info.get("target_max_relative")
            if not other or other not in groups or "numba" not in groups[other] or "numba" not in groups[group]:
                continue
            t, t_other = groups[group]["numba"], groups[other]["numba"]
            ratio = t / t_other
            ok = bound is None or ratio <= bound
            lines.append(f"| {group} | {_fmt_time(t)} | {other} | {_fmt_time(t_other)} | {ratio:.2f}x | "
                         f"{f'<= {bound:g}x' if bound else '-'} | {'yes' if ok else 'NO'} |")
    return "\n".join(lines) if len(lines) > 2 else ""


@pytest.hookimpl(trylast=True)
def pytest_terminal_summary(terminalreporter, config):
    bs = getattr(config, "_benchmarksession", None)
    if bs is None or not bs.benchmarks:
        return
    table = summary_table(bs.benchmarks)
    header = (f"Benchmarks (medians; {platform.processor() or platform.machine()}, "
              f"NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS')}, N = 2000 particles)\n\n")
    terminalreporter.write_sep("=", "kernel speed summary")
    terminalreporter.write_line(table)
    LAST_RUN.write_text("# Last benchmark run (machine-written by benchmarks/conftest.py)\n\n" + header
                        + table + "\n")
