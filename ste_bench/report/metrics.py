"""Evaluation metrics with 95% confidence intervals: pure functions over per-episode arrays.

Definitions (Sec. V-B of the CIG-RL paper; the metrics section of docs/design.md):

* SR, success rate = k / n over n episodes with k successes.  Interval: Wilson score,
      centre = (p + z^2/(2n)) / (1 + z^2/n),  half = z sqrt(p(1-p)/n + z^2/(4n^2)) / (1 + z^2/n),
  with p = k/n and z = Phi^-1(1 - alpha/2) (1.959964 for 95%; ``statistics.NormalDist``), the formula of
  ``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")`` (tests/test_metrics.py compares the
  two).  Written out rather than called because every `ste-bench run` prints an SR interval and
  importing scipy.stats costs ~0.5 s of CPU per process.  It stays inside [0, 1] and is sensible at
  p = 0 or 1, where the normal (Wald) interval collapses.
* MTD, mean travel distance = mean of ``distance_m`` over the successful episodes only.  Interval:
  percentile bootstrap of the mean (``n_boot`` resamples from a seeded generator, so repeatable).
* Decision time per step = sum_i(mean_i * n_i) / sum_i(n_i) over episodes i with n_i decisions (every
  decision weighs the same); interval: bootstrap over episodes (episodes are the independent units).
  The p95 row is the mean over episodes of each episode's 95th-percentile decision time (the per-step
  times themselves are not stored), with the same bootstrap.
* Paired comparison of planners A and B on the same scenario ids:
  SR difference = SR_A - SR_B with a paired bootstrap interval (one resample of scenario ids for both);
  exact McNemar test on the discordant pairs b = #(A ok, B fail), c = #(A fail, B ok):
      p = min(1, 2 * P[Binom(b + c, 1/2) <= min(b, c)])   (p = 1 when b + c = 0),
  the two-sided exact binomial test ``scipy.stats.binomtest(b, b + c, 0.5).pvalue`` (finite for any
  number of pairs; the bootstraps stay hand-written: their seeded resamples are the published numbers).
  MTD difference = mean(dist_A - dist_B) over the scenarios both solved, paired bootstrap interval.
* Several training seeds of one planner (``pooled_*``): the pooled value over every episode of every
  seed, with a two-level bootstrap interval (resample seeds, then episodes within each drawn seed;
  ``stratified_bootstrap_ratio``), so the interval covers the seed-to-seed spread as well.
* Paired comparison of A and B when either pools several training seeds (``paired_pooled_comparison``,
  on ``paired_pooled_difference``): SR_A - SR_B on the scenarios every seed shares, with a two-level
  paired bootstrap interval (resample the training seeds of A and of B, then the scenario columns, the
  same for both); the difference is significant at 1 - conf when that interval excludes 0.

Every function returns NaN (and NaN bounds) where a quantity is undefined (e.g. MTD with no success).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

DEFAULT_N_BOOT = 10_000
DEFAULT_SEED = 0


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its confidence interval and the number of units it rests on."""

    value: float
    lo: float
    hi: float
    n: int

    def format(self, scale: float = 1.0, digits: int = 3, unit: str = "") -> str:
        """``value [lo, hi]`` with each number multiplied by ``scale``."""
        if math.isnan(self.value):
            return "n/a"
        f = f"{{:.{digits}f}}"
        u = f" {unit}" if unit else ""
        return f"{f.format(self.value * scale)}{u} [{f.format(self.lo * scale)}, {f.format(self.hi * scale)}]"


_NAN = float("nan")


def _check_conf(conf: float) -> None:
    if not 0.0 < conf < 1.0:
        raise ValueError(f"conf={conf} must lie in (0, 1)")


def wilson_interval(k: int, n: int, conf: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion k/n (see the module docstring); NaN when n = 0."""
    _check_conf(conf)
    if n <= 0:
        return _NAN, _NAN
    if not 0 <= k <= n:
        raise ValueError(f"k={k} must lie in [0, n={n}]")
    z = NormalDist().inv_cdf(0.5 + 0.5 * conf)
    p = k / n
    t = 1.0 + z * z / n
    centre = (p + z * z / (2.0 * n)) / t
    half = z / t * math.sqrt(p * (1.0 - p) / n + (z / (2.0 * n)) ** 2)
    # At k = 0 (k = n) the bound is exactly 0 (1); say so rather than leave a rounding residue.
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


def success_rate(success, conf: float = 0.95) -> Estimate:
    """SR of a (n,) bool array, with its Wilson interval."""
    s = np.asarray(success, dtype=bool)
    n, k = int(s.size), int(s.sum())
    lo, hi = wilson_interval(k, n, conf)
    return Estimate(k / n if n else _NAN, lo, hi, n)


def _percentile_ci(samples: np.ndarray, conf: float) -> tuple[float, float]:
    a = (1.0 - conf) / 2.0
    lo, hi = np.quantile(samples, [a, 1.0 - a])
    return float(lo), float(hi)


_BLOCK = 1000  # resamples per block: bounds memory at _BLOCK * n indices for n = 1,000 episodes


def _bootstrap(stat, n: int, n_boot: int, seed: int) -> np.ndarray:
    """(n_boot,) values of ``stat(idx)`` for blocks of index resamples ``idx`` of shape (B, n)."""
    if n_boot < 1:
        raise ValueError(f"n_boot={n_boot} must be >= 1")
    rng = np.random.default_rng(seed)
    out = []
    for start in range(0, n_boot, _BLOCK):
        out.append(stat(rng.integers(0, n, size=(min(_BLOCK, n_boot - start), n))))
    return np.concatenate(out)


def bootstrap_mean(values, conf: float = 0.95, n_boot: int = DEFAULT_N_BOOT,
                   seed: int = DEFAULT_SEED) -> Estimate:
    """Mean of a (n,) array with a percentile-bootstrap interval (seeded; NaN when n = 0)."""
    v = np.asarray(values, dtype=np.float64)
    n = int(v.size)
    if n == 0:
        return Estimate(_NAN, _NAN, _NAN, 0)
    means = _bootstrap(lambda idx: v[idx].mean(axis=1), n, n_boot, seed)
    lo, hi = _percentile_ci(means, conf)
    return Estimate(float(v.mean()), lo, hi, n)


def mean_travel_distance(distance_m, success, conf: float = 0.95, n_boot: int = DEFAULT_N_BOOT,
                         seed: int = DEFAULT_SEED) -> Estimate:
    """MTD: mean ``distance_m`` (m) over successful episodes, with a bootstrap interval."""
    d = np.asarray(distance_m, dtype=np.float64)
    s = np.asarray(success, dtype=bool)
    if d.shape != s.shape:
        raise ValueError(f"distance_m {d.shape} and success {s.shape} must have the same shape")
    return bootstrap_mean(d[s], conf, n_boot, seed)


def _ratio_bootstrap(num: np.ndarray, den: np.ndarray, conf: float, n_boot: int, seed: int) -> Estimate:
    """sum(num) / sum(den) with a bootstrap over the units (rows)."""
    n = int(num.size)
    if n == 0 or den.sum() <= 0:
        return Estimate(_NAN, _NAN, _NAN, n)

    def ratio(idx):
        d = den[idx].sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(d > 0, num[idx].sum(axis=1) / d, np.nan)

    ratios = _bootstrap(ratio, n, n_boot, seed)
    ratios = ratios[np.isfinite(ratios)]
    lo, hi = _percentile_ci(ratios, conf)
    return Estimate(float(num.sum() / den.sum()), lo, hi, n)


def decision_time(mean_s, n_decisions, p95_s=None, conf: float = 0.95, n_boot: int = DEFAULT_N_BOOT,
                  seed: int = DEFAULT_SEED) -> dict[str, Estimate]:
    """Decision time per step, in s: ``{"mean": ..., "p95": ...}`` (see the module docstring).

    Args:
        mean_s: (n,) per-episode mean decision time, s (NaN for an episode with no decision).
        n_decisions: (n,) decisions per episode.
        p95_s: (n,) per-episode 95th-percentile decision time, s, or None.
    """
    m = np.asarray(mean_s, dtype=np.float64)
    k = np.asarray(n_decisions, dtype=np.float64)
    keep = (k > 0) & np.isfinite(m)
    out = {"mean": _ratio_bootstrap(m[keep] * k[keep], k[keep], conf, n_boot, seed)}
    if p95_s is not None:
        p = np.asarray(p95_s, dtype=np.float64)
        out["p95"] = bootstrap_mean(p[keep & np.isfinite(p)], conf, n_boot, seed)
    return out


def mcnemar_exact(b: int, c: int) -> float:
    """Two-sided exact McNemar p-value for discordant counts b and c (binomial test at 1/2).

    ``scipy.stats.binomtest(b, b + c, 0.5).pvalue``, which for p = 1/2 equals
    ``min(1, 2 * P[Binom(b + c, 1/2) <= min(b, c)])``; 1 when there is no discordant pair.
    """
    if b < 0 or c < 0:
        raise ValueError("discordant counts must be >= 0")
    m = int(b) + int(c)
    if m == 0:
        return 1.0
    from scipy.stats import binomtest

    return min(1.0, float(binomtest(int(b), m, 0.5).pvalue))


@dataclass(frozen=True)
class PairedComparison:
    """A - B on shared scenarios.  ``sr_diff`` and ``mtd_diff`` carry paired bootstrap intervals."""

    n_shared: int
    sr_a: float
    sr_b: float
    sr_diff: Estimate
    a_only: int  # b: A succeeded, B failed
    b_only: int  # c: A failed, B succeeded
    mcnemar_p: float
    mtd_diff: Estimate  # over scenarios both solved, m


def paired_comparison(ids_a, success_a, distance_a, ids_b, success_b, distance_b, conf: float = 0.95,
                      n_boot: int = DEFAULT_N_BOOT, seed: int = DEFAULT_SEED) -> PairedComparison:
    """Compare planners A and B on the scenario ids they share (others are ignored).

    Args:
        ids_*: (n_*,) scenario ids (distinct within each planner).
        success_*: (n_*,) bools.  distance_*: (n_*,) travel distances, m.
    """
    ia, ib = np.asarray(ids_a), np.asarray(ids_b)
    for name, ids in (("A", ia), ("B", ib)):
        if np.unique(ids).size != ids.size:
            raise ValueError(f"planner {name} has duplicate scenario ids")
    shared, xa, xb = np.intersect1d(ia, ib, return_indices=True)
    sa = np.asarray(success_a, dtype=bool)[xa]
    sb = np.asarray(success_b, dtype=bool)[xb]
    da = np.asarray(distance_a, dtype=np.float64)[xa]
    db = np.asarray(distance_b, dtype=np.float64)[xb]
    n = int(shared.size)
    b, c = int((sa & ~sb).sum()), int((~sa & sb).sum())
    if n == 0:
        nan_est = Estimate(_NAN, _NAN, _NAN, 0)
        return PairedComparison(0, _NAN, _NAN, nan_est, 0, 0, 1.0, nan_est)
    diff = sa.astype(np.float64) - sb.astype(np.float64)
    sr_diff = bootstrap_mean(diff, conf, n_boot, seed)
    both = sa & sb
    mtd_diff = bootstrap_mean(da[both] - db[both], conf, n_boot, seed)
    return PairedComparison(n, float(sa.mean()), float(sb.mean()), sr_diff, b, c, mcnemar_exact(b, c),
                            mtd_diff)


def summarise(df, conf: float = 0.95, n_boot: int = DEFAULT_N_BOOT, seed: int = DEFAULT_SEED) -> dict:
    """The headline metrics of one results table (a DataFrame from ``load_results``).

    Returns:
        ``{"n", "sr", "mtd", "decision_mean", "decision_p95", "reasons"}``: Estimates (SR as a fraction,
        MTD in m, decision times in s) and a dict reason -> episode count.
    """
    dt = decision_time(df["decision_time_mean_s"], df["n_decisions"], df["decision_time_p95_s"],
                       conf, n_boot, seed)
    return {
        "n": len(df),
        "sr": success_rate(df["success"], conf),
        "mtd": mean_travel_distance(df["distance_m"], df["success"], conf, n_boot, seed),
        "decision_mean": dt["mean"],
        "decision_p95": dt["p95"],
        "reasons": {str(k): int(v) for k, v in df["reason"].value_counts().sort_index().items()},
    }


# ----------------------------------------------------------------------------- several training seeds

def stratified_bootstrap_ratio(nums, dens, conf: float = 0.95, n_boot: int = DEFAULT_N_BOOT,
                               seed: int = DEFAULT_SEED) -> Estimate:
    """Pooled sum(num) / sum(den) over several training seeds, with a two-level bootstrap interval.

    One resample draws S seeds with replacement from the S given, then, within each drawn seed,
    n_s of its episodes with replacement (a seed's scenarios are resampled afresh each time it is
    drawn), and evaluates the pooled ratio on what it drew.  The interval is the percentile interval
    of ``n_boot`` such resamples, so it covers the spread between seeds AND between scenarios, the
    stratified bootstrap of Agarwal et al. (2021, rliable) taken one level further down.

    Written here rather than taken from the ``rliable`` package: rliable 1.2 (an sdist only) requires
    ``arch``, ``absl-py`` and ``seaborn``, and its StratifiedBootstrap resamples runs within tasks,
    not episodes within runs; this is the one function we need, pure NumPy and seeded.

    With den = 1 per episode the ratio is a mean (SR when num is the success indicator); with
    num = distance x success and den = success it is the MTD over successful episodes; with
    num = mean decision time x decisions and den = decisions it is the decision time per step.
    For S seeds of n episodes each and den = 1 its bootstrap variance is
    (V_between + V_within / n) / S, V_between the (1/S) variance of the seed means and V_within the
    mean (1/n) variance within a seed (tested against this in tests/test_tables_metrics.py).

    Args:
        nums, dens: one (n_s,) float array per seed (the same length within a seed).
    Returns:
        The pooled ratio over every episode of every seed, its interval, and n = all episodes.
        NaN (and NaN bounds) when there is no seed or the pooled denominator is 0; resamples whose
        denominator is 0 are left out of the interval.
    """
    _check_conf(conf)
    if n_boot < 1:
        raise ValueError(f"n_boot={n_boot} must be >= 1")
    num = [np.asarray(a, dtype=np.float64) for a in nums]
    den = [np.asarray(a, dtype=np.float64) for a in dens]
    if len(num) != len(den) or any(a.shape != b.shape or a.ndim != 1 for a, b in zip(num, den, strict=False)):
        raise ValueError("nums and dens must be one pair of equal-length 1-D arrays per seed")
    n_total = int(sum(a.size for a in num))
    total_den = float(sum(a.sum() for a in den))
    if not num or n_total == 0 or total_den <= 0:
        return Estimate(_NAN, _NAN, _NAN, n_total)
    point = float(sum(a.sum() for a in num)) / total_den
    r = _stratified_replicates(num, den, n_boot, seed)
    r = r[np.isfinite(r)]
    if r.size == 0:
        return Estimate(point, _NAN, _NAN, n_total)
    lo, hi = _percentile_ci(r, conf)
    return Estimate(point, lo, hi, n_total)


def paired_pooled_difference(a, b, conf: float = 0.95, n_boot: int = DEFAULT_N_BOOT,
                             seed: int = DEFAULT_SEED, same_seeds: bool = False) -> Estimate:
    """mean(a) - mean(b) for two configurations, each trained with several seeds and evaluated on the
    same scenarios: the paired, seed-pooled difference of a study arm against its baseline.

    Args:
        a: (S_a, n) values (e.g. 0/1 success) of configuration A, one row per training seed, column j
            the same scenario in every row and in ``b``.
        b: (S_b, n) values of configuration B on the same n scenarios.
        same_seeds: row s of A and row s of B are the same trained model (two evaluation options of
            one checkpoint): the rows are then drawn jointly too (S_a must equal S_b).
    Returns:
        The difference of the pooled means and its percentile interval over ``n_boot`` two-level
        resamples: each draws S_a rows of A and S_b rows of B with replacement (the spread between
        training seeds) and n scenario columns with replacement, the same columns for A and B (the
        pairing: scenario difficulty cancels); n = the scenarios.
    """
    _check_conf(conf)
    if n_boot < 1:
        raise ValueError(f"n_boot={n_boot} must be >= 1")
    a, b = np.atleast_2d(np.asarray(a, dtype=np.float64)), np.atleast_2d(np.asarray(b, dtype=np.float64))
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1]:
        raise ValueError(f"a {a.shape} and b {b.shape} must be (seeds, n) arrays over the same n scenarios")
    n = a.shape[1]
    if same_seeds and a.shape[0] != b.shape[0]:
        raise ValueError(f"same_seeds needs as many rows in a {a.shape} as in b {b.shape}")
    if n == 0 or a.shape[0] == 0 or b.shape[0] == 0:
        return Estimate(_NAN, _NAN, _NAN, n)
    point = float(a.mean() - b.mean())
    rng = np.random.default_rng(seed)
    reps = []
    for start in range(0, n_boot, _BLOCK):
        k = min(_BLOCK, n_boot - start)
        # per-scenario means over the drawn seeds, (k, n) each, then the drawn scenario columns
        rows_a = rng.integers(0, a.shape[0], size=(k, a.shape[0]))
        rows_b = rows_a if same_seeds else rng.integers(0, b.shape[0], size=(k, b.shape[0]))
        ma, mb = a[rows_a].mean(axis=1), b[rows_b].mean(axis=1)
        cols = rng.integers(0, n, size=(k, n))
        reps.append(np.take_along_axis(ma - mb, cols, axis=1).mean(axis=1))
    lo, hi = _percentile_ci(np.concatenate(reps), conf)
    return Estimate(point, lo, hi, n)


@dataclass(frozen=True)
class PooledPairedComparison:
    """A - B where A and B are each one or more training seeds evaluated on the same scenarios: the
    seed-aware paired comparison of ``paired_pooled_comparison``."""

    n_shared: int       # scenarios every folder of A and of B has
    n_seeds_a: int
    n_seeds_b: int
    sr_a: float         # pooled over A's seeds, on the shared scenarios
    sr_b: float
    sr_diff: Estimate   # ``paired_pooled_difference``: the two-level paired bootstrap interval

    @property
    def excludes_zero(self) -> bool:
        """True when the interval of ``sr_diff`` lies wholly above or below 0 (a two-sided bootstrap test
        at 1 - conf); False when it touches 0 or is undefined."""
        lo, hi = self.sr_diff.lo, self.sr_diff.hi
        return not (math.isnan(lo) or math.isnan(hi)) and (lo > 0.0 or hi < 0.0)


def paired_pooled_comparison(ids_a, success_a, ids_b, success_b, conf: float = 0.95,
                             n_boot: int = DEFAULT_N_BOOT, seed: int = DEFAULT_SEED,
                             same_seeds: bool = False) -> PooledPairedComparison:
    """SR of A - SR of B, each pooled over its training seeds, paired on the scenarios all of them share.

    The seed-aware counterpart of ``paired_comparison``'s McNemar test: ``paired_pooled_difference`` on
    the (seeds, shared scenarios) success arrays, so the interval covers the spread between training
    seeds as well as between scenarios.

    Args:
        ids_a, success_a: one (n_s,) array of scenario ids (distinct within a seed) and one of bools per
            training seed of A.
        ids_b, success_b: the same for B.
        same_seeds: the s-th seed of A and of B are the same trained model (``paired_pooled_difference``).
    Returns:
        The comparison on the scenario ids every seed of A and of B has (others are ignored); NaN
        values and interval when there is none.
    """
    if len(ids_a) != len(success_a) or len(ids_b) != len(success_b):
        raise ValueError("give one array of scenario ids per array of successes, for A and for B")
    ids = [np.asarray(i) for i in (*ids_a, *ids_b)]
    for k, i in enumerate(ids):
        if np.unique(i).size != i.size:
            raise ValueError(f"seed {k} of {'A' if k < len(ids_a) else 'B'} has duplicate scenario ids")
    shared = ids[0] if ids else np.array([])
    for i in ids[1:]:
        shared = np.intersect1d(shared, i)
    shared = np.unique(shared)

    def on_shared(id_list, success_list) -> np.ndarray:
        rows = []
        for i, s in zip(id_list, success_list, strict=True):
            i, s = np.asarray(i), np.asarray(s, dtype=bool)
            if i.shape != s.shape:
                raise ValueError(f"scenario ids {i.shape} and successes {s.shape} must have the same shape")
            order = np.argsort(i, kind="stable")
            rows.append(s[order][np.searchsorted(i[order], shared)])
        return np.array(rows, dtype=np.float64).reshape(len(rows), shared.size)

    a, b = on_shared(ids_a, success_a), on_shared(ids_b, success_b)
    n = int(shared.size)
    if n == 0 or a.shape[0] == 0 or b.shape[0] == 0:
        return PooledPairedComparison(n, a.shape[0], b.shape[0], _NAN, _NAN, Estimate(_NAN, _NAN, _NAN, n))
    diff = paired_pooled_difference(a, b, conf, n_boot, seed, same_seeds=same_seeds)
    return PooledPairedComparison(n, a.shape[0], b.shape[0], float(a.mean()), float(b.mean()), diff)


def pooled_success_rate(successes, conf: float = 0.95, n_boot: int = DEFAULT_N_BOOT,
                        seed: int = DEFAULT_SEED) -> Estimate:
    """SR pooled over training seeds (one (n_s,) bool array each), two-level bootstrap interval."""
    s = [np.asarray(a, dtype=bool).astype(np.float64) for a in successes]
    return stratified_bootstrap_ratio(s, [np.ones_like(a) for a in s], conf, n_boot, seed)


def pooled_mean_over_successes(values, successes, conf: float = 0.95, n_boot: int = DEFAULT_N_BOOT,
                               seed: int = DEFAULT_SEED) -> Estimate:
    """Mean of ``values`` over successful episodes (MTD from ``distance_m``, SN from ``steps``) pooled
    over training seeds, with the two-level bootstrap interval; n = successful episodes."""
    s = [np.asarray(a, dtype=bool).astype(np.float64) for a in successes]
    v = [np.where(m > 0, np.asarray(a, dtype=np.float64), 0.0) for a, m in zip(values, s, strict=True)]
    est = stratified_bootstrap_ratio([a * m for a, m in zip(v, s, strict=True)], s, conf, n_boot, seed)
    return Estimate(est.value, est.lo, est.hi, int(sum(m.sum() for m in s)))


def pooled_decision_time(mean_s, n_decisions, conf: float = 0.95, n_boot: int = DEFAULT_N_BOOT,
                         seed: int = DEFAULT_SEED) -> Estimate:
    """Decision time per step (s) pooled over training seeds, as ``decision_time``'s mean, with the
    two-level bootstrap interval; n = episodes with at least one decision."""
    nums, dens = [], []
    for m, k in zip(mean_s, n_decisions, strict=True):
        m = np.asarray(m, dtype=np.float64)
        k = np.asarray(k, dtype=np.float64)
        keep = (k > 0) & np.isfinite(m)
        nums.append(m[keep] * k[keep])
        dens.append(k[keep])
    return stratified_bootstrap_ratio(nums, dens, conf, n_boot, seed)


def _stratified_replicates(num: list, den: list, n_boot: int, seed: int) -> np.ndarray:
    """(n_boot,) two-level bootstrap replicates of the pooled ratio (NaN where the denominator is 0)."""
    s_count = len(num)
    rng = np.random.default_rng(seed)
    ratios = []
    for start in range(0, n_boot, _BLOCK):
        b = min(_BLOCK, n_boot - start)
        drawn = rng.integers(0, s_count, size=(b, s_count))  # level 1: which seeds
        top = np.zeros(b)
        bottom = np.zeros(b)
        for k in range(s_count):  # position k of the drawn seed list
            for s in range(s_count):
                rows = np.flatnonzero(drawn[:, k] == s)
                if rows.size == 0 or num[s].size == 0:
                    continue
                idx = rng.integers(0, num[s].size, size=(rows.size, num[s].size))  # level 2: episodes
                top[rows] += num[s][idx].sum(axis=1)
                bottom[rows] += den[s][idx].sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            ratios.append(np.where(bottom > 0, top / bottom, np.nan))
    return np.concatenate(ratios)
