"""matplotlib for files only: the Agg backend, one house style, and deterministic saving.

``pyplot()`` selects Agg before pyplot is imported (no display is ever needed), so importing
``ste_bench.report`` never imports matplotlib; ``save(fig, path)`` writes PNG or PDF by suffix with no
creation date in the PDF, so regenerating a figure from the same data gives the same bytes.
"""

from __future__ import annotations

import os
from pathlib import Path

#: Suffixes ``save`` writes.
FORMATS = (".png", ".pdf")
#: PNG resolution: sharp on screen, a few hundred KB at most for these figures.
PNG_DPI = 150


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend, with the suite's small house style."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({
        "font.size": 9, "axes.titlesize": 9.5, "axes.labelsize": 9, "legend.fontsize": 7.5,
        "xtick.labelsize": 8, "ytick.labelsize": 8, "figure.dpi": 100, "savefig.dpi": PNG_DPI,
        "pdf.fonttype": 42, "svg.hashsalt": "ste-bench",
    })
    return plt


def check_suffix(path: str | Path) -> Path:
    """``path`` when it ends in .png or .pdf, else ValueError naming the choices."""
    p = Path(path)
    if p.suffix.lower() not in FORMATS:
        raise ValueError(f"{p}: the figure file must end in .png or .pdf (got {p.suffix or 'no suffix'!r})")
    return p


def _write(fig, p: Path) -> None:
    """Write ``fig`` to a temporary file beside ``p``, then rename it: a full disk or a kill leaves the
    old ``p`` whole, never a truncated figure."""
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.name}.tmp{p.suffix}")
    try:
        if p.suffix.lower() == ".pdf":
            fig.savefig(tmp, format="pdf", metadata={"CreationDate": None, "ModDate": None})
        else:
            fig.savefig(tmp, format="png", dpi=PNG_DPI, metadata={"Software": None})
        os.replace(tmp, p)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def save(fig, path: str | Path) -> Path:
    """Write ``fig`` to ``path`` (.png or .pdf), making its folder; closes the figure; returns the path."""
    import matplotlib.pyplot as plt

    p = check_suffix(path)
    try:
        _write(fig, p)
    finally:
        plt.close(fig)
    return p


def save_both(fig, stem: str | Path) -> list[Path]:
    """Write ``fig`` as ``stem.png`` and ``stem.pdf``, and what it draws as ``stem.data.json``
    (``figure_data``: checked against the results by a slow test); closes the figure; returns the PNG
    and PDF paths."""
    import matplotlib.pyplot as plt

    from .figure_data import write_figure_data

    out = [Path(f"{stem}{suffix}") for suffix in FORMATS]
    try:
        for p in out:
            _write(fig, p)
        write_figure_data(fig, stem)
    finally:
        plt.close(fig)
    return out
