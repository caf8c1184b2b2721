"""The statistics behind one table cell: a row's SR, MTD, steps and decision time, and its paired test.

A row rests on one results folder or on several folders of one planner/variant/profile that differ
only in the training seed.  One folder: SR with its Wilson interval, MTD / SN with the seeded
bootstrap, decision time as ``metrics.decision_time``.  Several seeds: the pooled value over every
episode of every seed with the two-level (seeds, then scenarios) bootstrap of
``metrics.stratified_bootstrap_ratio``.  Everything is memoised per folder, so a folder that appears
in several tables is computed once per ``make tables``.

The paired test of a row against a reference: ``StatsCache.paired`` (one folder against one folder,
``metrics.paired_comparison``: the exact McNemar test) and ``StatsCache.paired_pooled`` (folders of
several training seeds against the reference's, ``metrics.paired_pooled_comparison``: the seed-aware
two-level paired bootstrap).
"""

from __future__ import annotations

from functools import cached_property

from . import metrics as M
from .results_catalog import Folder


def _success_radius(env: str) -> float:
    """The success radius (m) of the env preset ``env``."""
    from ..envs import load_env

    return load_env(env).success_radius


class RowStats:
    """SR, MTD (m), SN (steps) and CT (s per decision) of one folder or of seeds pooled."""

    def __init__(self, folders: tuple[Folder, ...]):
        if not folders:
            raise ValueError("a row needs at least one results folder")
        self.folders = folders

    @property
    def pooled(self) -> bool:
        return len(self.folders) > 1

    def _cols(self, name: str) -> list:
        return [f.df[name].to_numpy() for f in self.folders]

    @cached_property
    def sr(self) -> M.Estimate:
        if not self.pooled:
            return M.success_rate(self._cols("success")[0])
        return M.pooled_success_rate(self._cols("success"))

    @cached_property
    def sr_end(self) -> M.Estimate:
        """"SR at end": the share of episodes whose final estimate lies within the env's success radius,
        declared or not (an episode that ran out of steps or left the area counts when its estimate is
        close), so a planner that finds the source but never brings the filter to the stop rule shows."""
        radius = _success_radius(self.folders[0].env)
        near = [f.df["error_m"].to_numpy() <= radius for f in self.folders]
        if not self.pooled:
            return M.success_rate(near[0])
        return M.pooled_success_rate(near)

    def _over_successes(self, column: str) -> M.Estimate:
        if not self.pooled:
            return M.mean_travel_distance(self._cols(column)[0], self._cols("success")[0])
        return M.pooled_mean_over_successes(self._cols(column), self._cols("success"))

    @cached_property
    def mtd(self) -> M.Estimate:
        """Mean travel distance over successful episodes, m (n = successful episodes)."""
        return self._over_successes("distance_m")

    @cached_property
    def sn(self) -> M.Estimate:
        """Mean number of steps over successful episodes (n = successful episodes)."""
        return self._over_successes("steps")

    @cached_property
    def ct(self) -> M.Estimate:
        """Mean decision time per step, s (every decision weighs the same)."""
        if not self.pooled:
            f = self.folders[0]
            return M.decision_time(f.df["decision_time_mean_s"], f.df["n_decisions"])["mean"]
        return M.pooled_decision_time(self._cols("decision_time_mean_s"), self._cols("n_decisions"))


class StatsCache:
    """RowStats per tuple of folders and paired comparisons per (folder, reference), computed once."""

    def __init__(self) -> None:
        self._rows: dict[tuple[str, ...], RowStats] = {}
        self._pairs: dict[tuple[str, str], M.PairedComparison] = {}
        self._pooled_pairs: dict[tuple, M.PooledPairedComparison] = {}

    def row(self, folders) -> RowStats:
        folders = tuple(folders)
        key = tuple(f.rel for f in folders)
        if key not in self._rows:
            self._rows[key] = RowStats(folders)
        return self._rows[key]

    def paired(self, a: Folder, ref: Folder) -> M.PairedComparison:
        """``metrics.paired_comparison`` of folder ``a`` (A) against the reference folder (B)."""
        key = (a.rel, ref.rel)
        if key not in self._pairs:
            x, y = a.df, ref.df
            self._pairs[key] = M.paired_comparison(x["scenario_id"], x["success"], x["distance_m"],
                                                   y["scenario_id"], y["success"], y["distance_m"])
        return self._pairs[key]

    def paired_pooled(self, folders, ref_folders, conf: float = 0.95) -> M.PooledPairedComparison:
        """``metrics.paired_pooled_comparison`` of the seeds ``folders`` (A) against the reference's
        seeds ``ref_folders`` (B), on the scenarios all of them share."""
        folders, ref_folders = tuple(folders), tuple(ref_folders)
        key = (tuple(f.rel for f in folders), tuple(f.rel for f in ref_folders), conf)
        if key not in self._pooled_pairs:
            self._pooled_pairs[key] = M.paired_pooled_comparison(
                [f.df["scenario_id"].to_numpy() for f in folders], [f.df["success"].to_numpy() for f in folders],
                [f.df["scenario_id"].to_numpy() for f in ref_folders],
                [f.df["success"].to_numpy() for f in ref_folders], conf=conf)
        return self._pooled_pairs[key]
