"""What a figure draws, as data: ``<stem>.data.json`` beside its PNG and PDF.

Why: a figure's bytes change with matplotlib's version and fonts, so a committed PNG cannot be checked
against the rows it draws; its data can.  ``figure_data(fig)`` reads the numbers back from the artists
matplotlib holds (every axes' title and labels, lines, error bars, bands, scatter points, meshes and
images),
rounded to ``DIGITS`` significant digits, and ``save_both`` writes them beside the figure.  A slow test
regenerates every figure from the committed results and compares its data with the committed file, so a
figure that lags its rows is caught.

An array of more than ``LISTED`` numbers (a training curve, an image of Fig. 4's reading maps) is
summarised by its shape, first, last, min, max and mean and a sha256 of its values rounded to ``DIGITS``
digits, not listed value by value.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np

#: Significant digits kept of every drawn number: far below what a figure can show, far above the
#: last-bit noise of a recomputation.
DIGITS = 9
SUFFIX = ".data.json"


#: Arrays of more numbers than this are written as a summary (count, first, last, min, max, mean and a
#: sha256 of the rounded values), not value by value: the file stays small and still catches any change.
LISTED = 40


def _num(v) -> float | None:
    v = float(v)
    if not math.isfinite(v):
        return None
    return float(f"{v:.{DIGITS}g}")


def _rounded(values) -> np.ndarray:
    a = np.asarray(values, dtype=float).ravel()
    return np.array([float(f"{v:.{DIGITS}g}") if math.isfinite(v) else np.nan for v in a])


def _values(values) -> list | dict:
    """The numbers of an array: listed (nested as drawn) up to ``LISTED`` of them, else summarised."""
    a = np.asarray(values, dtype=float)
    if a.size <= LISTED:
        return [_values(row) if np.ndim(row) else _num(row) for row in a] if a.ndim else [_num(a)]
    r = _rounded(a)
    finite = r[np.isfinite(r)]
    stats = (finite[0], finite[-1], finite.min(), finite.max(), finite.mean()) if finite.size else (np.nan,) * 5
    return {"shape": list(a.shape), "sha256": hashlib.sha256(r.tobytes()).hexdigest(),
            **{k: _num(v) for k, v in zip(("first", "last", "min", "max", "mean"), stats, strict=True)}}


def _image(im) -> dict:
    return _values(np.ma.filled(np.ma.asarray(im.get_array(), dtype=float), np.nan))


def _axes(ax) -> dict:
    from matplotlib.collections import LineCollection, PathCollection, PolyCollection, QuadMesh

    out: dict = {"title": ax.get_title(), "xlabel": ax.get_xlabel(), "ylabel": ax.get_ylabel(), "lines": []}
    for line in ax.get_lines():
        out["lines"].append({"label": str(line.get_label()), "x": _values(line.get_xdata()),
                             "y": _values(line.get_ydata())})
    bands, points, segments, meshes = [], [], [], []
    for c in ax.collections:
        if isinstance(c, QuadMesh):  # pcolormesh: the cell values
            meshes.append(_image(c))
        elif isinstance(c, PolyCollection):
            bands.append([_values(p.vertices) for p in c.get_paths()])
        elif isinstance(c, PathCollection):
            points.append(_values(c.get_offsets()))
        elif isinstance(c, LineCollection):
            segments.append(_values(np.concatenate([np.asarray(s, dtype=float).ravel() for s in c.get_segments()]))
                            if c.get_segments() else [])
    for key, value in (("bands", bands), ("points", points), ("segments", segments), ("meshes", meshes)):
        if value:
            out[key] = value
    if ax.images:
        out["images"] = [_image(im) for im in ax.images]
    return out


def figure_data(fig) -> dict:
    """The numbers ``fig`` draws (module docstring), axes by axes in the figure's order."""
    return {"axes": [_axes(ax) for ax in fig.axes]}


def data_path(stem: str | Path) -> Path:
    return Path(f"{stem}{SUFFIX}")


def write_figure_data(fig, stem: str | Path) -> Path:
    """Write ``figure_data(fig)`` to ``stem.data.json`` (a temporary file renamed over it)."""
    from ..provenance import write_text_atomic

    path = data_path(stem)
    write_text_atomic(path, json.dumps(figure_data(fig), indent=1, sort_keys=True) + "\n")
    return path


__all__ = ["DIGITS", "LISTED", "SUFFIX", "data_path", "figure_data", "write_figure_data"]
