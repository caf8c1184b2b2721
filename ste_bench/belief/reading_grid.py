"""The reading grid: how a future sensor reading is discretised for the information measures.

Every information measure of ``ste_bench.belief.information`` (H(Z), MI of paper Eq. IG) sums over
discretised future readings z_hat, and the discretisation is the ONE convention below, shared by
every function there and by every consumer (Infotaxis, Entrotaxis, the DRL rewards).  Notation as in
``belief.information``: C_ik = C(p_k | theta_i) the mean concentration of Eq. 1 at candidate p_k under
particle i, and sigma_T(C)^2 = sigma_env^2 + beta^2 C^2 the reading's variance (Eq. 2).

Reading grid convention (``ReadingGrid``, ``make_grid``)
    * One grid per decision, shared by all K candidates, so their scores are comparable.
    * ``n_cells`` cells with *open end cells*: interior edges b_1 < ... < b_{n-1}, b_0 = -inf and
      b_n = +inf.  A cell's probability under particle i is the exact Gaussian mass
      P_ij = Phi((b_{j+1} - C_i) / sigma_i) - Phi((b_j - C_i) / sigma_i), so every row sums to 1 and
      no reading is ever lost off the end of the grid (a midpoint density times a cell width neither
      sums to 1 nor handles C > z_max; docs/design.md, section 8, lesson 3).
    * Default range: b_1 = z_min = min_ik(C_ik - k_sigma sigma_T(C_ik)),
      b_{n-1} = z_max = max_ik(C_ik + k_sigma sigma_T(C_ik)) over all candidates and particles, so
      no particle's prediction sits in an open end cell (where particles would be indistinguishable).
    * Default spacing "asinh": edges uniform in the variance-stabilised reading
      g(z) = asinh(beta z / sigma_env) / beta (g(z) = z / sigma_env when beta = 0), whose derivative is
      1 / sigma_T(z).  Every cell is then the same fraction of the local noise std.  A uniform grid over
      [z_min, z_max] makes cells much wider than sigma_env near zero whenever one particle sits near
      a candidate (C up to q / (4 pi D r_min), thousands of units), which understates the
      information in the low readings that most particles predict (docs/design.md, section 8,
      lesson 3; ``tests/test_information.py::test_asinh_grid_converges_faster_than_uniform``
      measures it).  "uniform" spacing stays available.
    * Default ``n_cells = 50``.

The choice and its evidence are recorded in docs/conventions.md, section 6.

Legacy reading values (``reading_grid = "legacy"``)
    The lab's public code's 20 future-reading values around the current reading, an explanatory option
    beside the default above (not a grid of cells): stated and made in ``belief.legacy_grid``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..sim.sensor import SensorModel

#: Default number of reading cells (including the two open end cells).
DEFAULT_N_CELLS = 50
#: Default half-width of the grid range beyond the extreme predictions, in units of sigma_T.
DEFAULT_K_SIGMA = 4.0
#: Default edge spacing: "asinh" (uniform in the variance-stabilised reading) or "uniform".
DEFAULT_SPACING = "asinh"


@dataclass(frozen=True, eq=False)
class ReadingGrid:
    """The discretisation of a future reading: ``n_cells`` cells, the two end cells open.

    Attributes:
        edges: (n_cells - 1,) strictly increasing interior cell edges b_1..b_{n-1}, concentration
            units.  Cell 0 is (-inf, b_1], cell n-1 is (b_{n-1}, +inf).
    """

    edges: np.ndarray

    def __post_init__(self) -> None:
        e = np.ascontiguousarray(self.edges, dtype=np.float64)
        if e.ndim != 1 or e.shape[0] < 1:
            raise ValueError(f"edges must be 1-D with at least one edge (2 cells), got shape {e.shape}")
        if not np.all(np.isfinite(e)) or np.any(np.diff(e) <= 0):
            raise ValueError("edges must be finite and strictly increasing")
        e.flags.writeable = False
        object.__setattr__(self, "edges", e)

    @property
    def n_cells(self) -> int:
        return self.edges.shape[0] + 1

    @property
    def z_min(self) -> float:
        """Lowest interior edge b_1: readings below it fall in the open low cell."""
        return float(self.edges[0])

    @property
    def z_max(self) -> float:
        """Highest interior edge b_{n-1}: readings above it fall in the open high cell."""
        return float(self.edges[-1])


#: The reading-grid conventions: "predictive" (the default above) and "legacy" (the public code's values).
READING_GRIDS = ("predictive", "legacy")
DEFAULT_READING_GRID = "predictive"


def check_reading_grid(reading_grid: str) -> str:
    """``reading_grid`` itself when it is one of ``READING_GRIDS``; else a one-line ValueError naming them."""
    if reading_grid not in READING_GRIDS:
        raise ValueError(f"reading_grid={reading_grid!r} must be one of "
                         + ", ".join(repr(g) for g in READING_GRIDS))
    return reading_grid


def stabilise(z, sensor: SensorModel):
    """The variance-stabilised reading g(z) = asinh(beta z / sigma_env) / beta, elementwise.

    dg/dz = 1 / sigma_T(z), so a unit of g is one local noise std; g(z) = z / sigma_env when beta = 0.
    ``z`` in concentration units, any shape; returns float64 of that shape, in sigma_T units.
    """
    if sensor.beta == 0.0:
        return np.asarray(z, dtype=np.float64) / sensor.sigma_env
    return np.arcsinh(sensor.beta * np.asarray(z, dtype=np.float64) / sensor.sigma_env) / sensor.beta


def unstabilise(g, sensor: SensorModel):
    """The inverse of ``stabilise``: z(g) = sinh(beta g) sigma_env / beta (g sigma_env when beta = 0)."""
    if sensor.beta == 0.0:
        return np.asarray(g, dtype=np.float64) * sensor.sigma_env
    return np.sinh(sensor.beta * np.asarray(g, dtype=np.float64)) * sensor.sigma_env / sensor.beta


def make_grid(
    concentrations,
    sensor: SensorModel,
    n_cells: int = DEFAULT_N_CELLS,
    k_sigma: float = DEFAULT_K_SIGMA,
    spacing: str = DEFAULT_SPACING,
    z_min: float | None = None,
    z_max: float | None = None,
) -> ReadingGrid:
    """The decision's reading grid (module docstring: "Reading grid convention").

    Args:
        concentrations: predicted mean concentrations C_ik, any shape (typically (K, N) from
            ``predicted_concentrations``), concentration units.  Only their extremes are used.
        sensor: the sensor model the filter assumes (sigma_env, beta).
        n_cells: number of cells (>= 2), the two open end cells included.
        k_sigma: the range reaches k_sigma * sigma_T beyond the lowest and highest prediction.
        spacing: "asinh" (default; uniform in asinh(beta z / sigma_env) / beta) or "uniform".
        z_min, z_max: override the lowest / highest interior edge (concentration units).

    Returns:
        A ``ReadingGrid`` with n_cells - 1 interior edges from z_min to z_max.
    """
    n_cells = int(n_cells)
    if n_cells < 2:
        raise ValueError(f"n_cells={n_cells} must be >= 2")
    if not (math.isfinite(k_sigma) and k_sigma >= 0):
        raise ValueError(f"k_sigma={k_sigma!r} must be a finite number >= 0")
    if spacing not in ("asinh", "uniform"):
        raise ValueError(f"spacing={spacing!r} must be 'asinh' or 'uniform'")
    c = np.asarray(concentrations, dtype=np.float64)
    if z_min is None or z_max is None:
        if c.size == 0 or not np.all(np.isfinite(c)):
            raise ValueError("concentrations must be non-empty and finite to set the grid range")
    if z_min is None:
        c_lo = float(c.min())
        z_min = c_lo - k_sigma * float(sensor.sigma_total(c_lo))
    if z_max is None:
        c_hi = float(c.max())
        z_max = c_hi + k_sigma * float(sensor.sigma_total(c_hi))
    z_min, z_max = float(z_min), float(z_max)
    if not z_max > z_min:
        # All predictions identical and k_sigma = 0: widen to one noise std either side.
        z_min, z_max = z_min - sensor.sigma_env, z_max + sensor.sigma_env
    if n_cells == 2:
        return ReadingGrid(np.array([0.5 * (z_min + z_max)]))
    if spacing == "uniform":
        edges = np.linspace(z_min, z_max, n_cells - 1)
    else:
        g = np.linspace(stabilise(z_min, sensor), stabilise(z_max, sensor), n_cells - 1)
        edges = unstabilise(g, sensor)
        edges[0], edges[-1] = z_min, z_max  # exact ends despite the round trip
    return ReadingGrid(edges)


__all__ = ["DEFAULT_K_SIGMA", "DEFAULT_N_CELLS", "DEFAULT_READING_GRID", "DEFAULT_SPACING", "READING_GRIDS",
           "ReadingGrid", "check_reading_grid", "make_grid", "stabilise", "unstabilise"]
