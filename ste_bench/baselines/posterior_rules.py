"""What space-aware infotaxis and DCEE share beyond the greedy candidate rule: their config (the greedy
rule's, on the default reading grid and its exact scores only) and the sign convention (both are costs
to minimise; the greedy rule maximises the negated cost, so its tie rule applies unchanged).

Both planners look one reading ahead exactly as Infotaxis does (the decision's reading grid of
``belief.reading_grid``, the candidates' cell probabilities of Eq. 2), but score a candidate by a
statistic of the posterior after that reading (``belief.posterior``) instead of its entropy drop.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..belief.information import DEFAULT_METHOD, DEFAULT_READING_GRID
from .greedy import InformationPlannerConfig


@dataclass(frozen=True)
class PosteriorPlannerConfig(InformationPlannerConfig):
    """The greedy rule's options (``greedy.InformationPlannerConfig``: n_headings, heading_offset,
    n_cells, k_sigma, spacing, tie_tol) on the default reading grid with exact cell probabilities:
    ``reading_grid`` must stay "predictive" (the legacy values are the public Infotaxis code's, with
    no cells to take posteriors over) and ``method`` "exact" (no tabulated twin of the posterior sums).
    Both are recorded in ``config()`` as for Infotaxis."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.reading_grid != DEFAULT_READING_GRID:
            raise ValueError(f"reading_grid={self.reading_grid!r}: this planner takes posteriors over the "
                             f"cells of the default grid; only {DEFAULT_READING_GRID!r} is supported")
        if self.method != DEFAULT_METHOD:
            raise ValueError(f"method={self.method!r}: this planner has exact cell probabilities only "
                             f"({DEFAULT_METHOD!r})")


__all__ = ["PosteriorPlannerConfig"]
