"""Model mismatch: the plume the filter and the planners assume, against the plume that makes the readings.

In the paper's simulations the particle filter knows the true plume parameters (D, tau, V, chi) of every
scenario.  A real robot never does.  An env can make the two differ (its ``[mismatch]`` and
``[meander]`` tables, ``EnvSpec.mismatch_*`` / ``meander_*``, ``--env-set mismatch_D=0.2``):

* **Parameter errors.**  The assumed plume is D (1 + e_D), tau (1 + e_tau), V (1 + e_V), chi + e_chi.
  With ``mismatch_draw = "fixed"`` the errors are the env's values for every scenario; with
  ``"uniform"`` each is drawn per scenario, independently and uniformly from [-|e|, +|e|], on the
  scenario's own seed branch (``SeedSequence(episode_seed, spawn_key=(MISMATCH_BRANCH,))``), so one
  scenario gets the same errors for every planner, every worker count and every run, and the streams of
  noise, filter and planner (``Scenario.episode_rngs``, children 0-2 of the same seed) are untouched.
* **A meandering wind.**  The true wind direction at reading t is chi + delta_t, where delta follows a
  stationary Gaussian AR(1) (a discretised Ornstein-Uhlenbeck process) in steps:
  delta_0 ~ N(0, s^2), delta_t = a delta_{t-1} + s sqrt(1 - a^2) eps_t, a = exp(-1 / T), eps_t ~ N(0, 1),
  with s = ``meander_std_deg`` and T = ``meander_corr_steps``, drawn on the branch
  ``MEANDER_BRANCH`` of the scenario's seed.  The filter assumes the mean direction (chi, plus e_chi if
  set).  Each reading is drawn from Eq. 1 at the wind of that moment (a quasi-steady plume: the field
  follows the wind at once, which is kinder to the filter than a real plume's lag).

What it is not: no obstacles, no change of D, tau or V over the episode, no sensor delay, no error in
the sensor noise model (sigma_env, beta stay known).  An env whose mismatch fields hold their
defaults gives the paper's setting exactly: ``assumed_plume`` returns the scenario's own plume and
``TruePlume`` the same constants at every step, so its rows are bit for bit those of before.
"""

from __future__ import annotations

import math

import numpy as np

from ..envs import MODEL_FIELDS, EnvSpec
from .plume import PlumeParams
from .scenario import Scenario

#: Spawn keys of the scenario's seed for the model errors and the meander (children 0-2 are the
#: episode's noise, filter and planner streams, ``Scenario.episode_rngs``).
MISMATCH_BRANCH = 3
MEANDER_BRANCH = 4


def _branch_rng(scenario: Scenario, branch: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(scenario.episode_seed, spawn_key=(branch,)))


def _has_errors(env: EnvSpec) -> bool:
    """True when the env sets a parameter error (a meander alone leaves the assumed plume true)."""
    return (env.mismatch_D, env.mismatch_tau, env.mismatch_V, env.mismatch_chi_deg) != (0.0, 0.0, 0.0, 0.0)


def model_errors(env: EnvSpec, scenario: Scenario) -> tuple[float, float, float, float]:
    """The scenario's (e_D, e_tau, e_V, e_chi in rad): the env's errors, or drawn (module docstring)."""
    e = (env.mismatch_D, env.mismatch_tau, env.mismatch_V, math.radians(env.mismatch_chi_deg))
    if env.mismatch_draw == "fixed":
        return e
    u = _branch_rng(scenario, MISMATCH_BRANCH).uniform(-1.0, 1.0, size=4)
    return tuple(float(abs(ei) * ui) for ei, ui in zip(e, u, strict=True))  # type: ignore[return-value]


def assumed_plume(env: EnvSpec, scenario: Scenario) -> PlumeParams:
    """The plume the filter and the planners assume on ``scenario`` under ``env`` (``Task.plume``): the
    true one when the env sets no parameter error (the same object's values, so rows are unchanged)."""
    true = scenario.plume
    if not _has_errors(env):
        return true
    e_d, e_tau, e_v, e_chi = model_errors(env, scenario)
    return PlumeParams(D=true.D * (1.0 + e_d), tau=true.tau * (1.0 + e_tau), V=true.V * (1.0 + e_v),
                       chi=true.chi + e_chi, r_min=true.r_min)


def meander_offsets(env: EnvSpec, scenario: Scenario, n: int) -> np.ndarray:
    """(n,) float64 offsets delta_0 .. delta_{n-1} of the true wind direction from its mean, rad (module
    docstring); zeros when the env has no meander."""
    if env.meander_std_deg == 0.0:
        return np.zeros(n)
    s = math.radians(env.meander_std_deg)
    a = math.exp(-1.0 / env.meander_corr_steps)
    eps = _branch_rng(scenario, MEANDER_BRANCH).standard_normal(n)
    out = np.empty(n)
    out[0] = s * eps[0]
    b = s * math.sqrt(1.0 - a * a)
    for t in range(1, n):
        out[t] = a * out[t - 1] + b * eps[t]
    return out


class TruePlume:
    """The plume that makes the readings of one episode: ``constants(t)`` for reading t (t = 0 at the start).

    Without a meander every step gets the scenario's own constants (one array, as before); with one,
    reading t sees the wind direction chi + delta_t (``meander_offsets``).  Readings past
    ``env.max_steps`` (a training env that senses again after a refused move) keep the last direction.
    """

    def __init__(self, scenario: Scenario, env: EnvSpec | None = None):
        """The truth of ``scenario`` under ``env``'s meander; ``env`` None: the scenario's plume, steady."""
        self._true = scenario.plume
        self._k = self._true.constants()
        meander = env is not None and env.meander_std_deg > 0.0
        self._offsets = meander_offsets(env, scenario, env.max_steps + 1) if meander else None
        self._cache: dict[int, np.ndarray] = {}

    @property
    def meanders(self) -> bool:
        return self._offsets is not None

    def chi(self, t: int) -> float:
        """The true wind direction at reading t, rad."""
        if self._offsets is None:
            return self._true.chi
        return self._true.chi + float(self._offsets[min(t, len(self._offsets) - 1)])

    def constants(self, t: int) -> np.ndarray:
        """The (5,) kernel constants (``PlumeParams.constants``) of the plume at reading t."""
        if self._offsets is None:
            return self._k
        t = min(t, len(self._offsets) - 1)
        k = self._cache.get(t)
        if k is None:
            p = self._true
            k = PlumeParams(D=p.D, tau=p.tau, V=p.V, chi=self.chi(t), r_min=p.r_min).constants()
            self._cache[t] = k
        return k


#: The robustness table's mismatch levels (``make tables``, ``paper_tables/specs/robustness.toml``): the
#: env fields each sets (as ``--env-set``); "none" is the env itself.  Errors are drawn per scenario
#: (``mismatch_draw = "uniform"``), so a level is a distribution of wrong models, not one wrong model.
LEVELS: dict[str, dict[str, object]] = {
    "none": {},
    "mild": {"mismatch_D": 0.2, "mismatch_tau": 0.2, "mismatch_V": 0.2, "mismatch_chi_deg": 10.0,
             "mismatch_draw": "uniform"},
    "strong": {"mismatch_D": 0.5, "mismatch_tau": 0.5, "mismatch_V": 0.5, "mismatch_chi_deg": 30.0,
               "mismatch_draw": "uniform"},
    "meander": {"meander_std_deg": 20.0, "meander_corr_steps": 20.0},
}


def model_fields(spec: dict) -> dict[str, object]:
    """The model-mismatch fields an env's ``to_dict()`` (a manifest's ``config.env.spec``) sets, with the
    defaults filled in: two specs have the same model exactly when these are equal."""
    return {f: spec.get(f, default) for f, default in MODEL_FIELDS.items()}


def level_of(spec: dict) -> str | None:
    """The name of the ``LEVELS`` entry whose model ``spec`` has, or None when it is none of them."""
    have = model_fields(spec)
    for name, fields in LEVELS.items():
        if have == {**MODEL_FIELDS, **fields}:
            return name
    return None


def describe(env: EnvSpec) -> str:
    """One line naming the env's model mismatch ("none" when the filter knows the truth)."""
    parts = []
    if _has_errors(env):
        uniform = env.mismatch_draw == "uniform"
        errs = [f"{name} ±{abs(100 * v):g} %" if uniform else f"{name} {100 * v:+g} %"
                for name, v in (("D", env.mismatch_D), ("tau", env.mismatch_tau), ("V", env.mismatch_V)) if v]
        if env.mismatch_chi_deg:
            errs.append(f"chi ±{abs(env.mismatch_chi_deg):g} deg" if uniform else f"chi {env.mismatch_chi_deg:+g} deg")
        how = "drawn per scenario" if env.mismatch_draw == "uniform" else "every scenario"
        parts.append(f"assumed plume off by {', '.join(errs)} ({how})")
    if env.meander_std_deg:
        parts.append(f"true wind meanders {env.meander_std_deg:g} deg around its mean "
                     f"(correlation {env.meander_corr_steps:g} steps)")
    return "; ".join(parts) if parts else "none"


#: The pattern of the real-world twins' mismatch (``scaled_pattern``): the "strong" parameter errors and
#: the meander together, as a real robot meets both.  ``ste_bench/envs/real_a.toml`` holds it at the
#: scale chosen by ``scripts/calibrate_real_mismatch.sh`` (docs/model_mismatch.md, section 3).
REAL_PATTERN: dict[str, float] = {"mismatch_D": 0.5, "mismatch_tau": 0.5, "mismatch_V": 0.5, "mismatch_chi_deg": 30.0,
                                  "meander_std_deg": 20.0}


def scaled_pattern(scale: float) -> dict[str, object]:
    """``REAL_PATTERN`` times ``scale`` (errors drawn per scenario), as env fields; ``scale`` in [0, 2)
    keeps every drawn D and tau positive."""
    if not 0.0 <= scale < 2.0:
        raise ValueError(f"scale {scale} must lie in [0, 2): at 2 a drawn D or tau error could reach -100 %")
    out: dict[str, object] = {k: round(v * scale, 10) for k, v in REAL_PATTERN.items()}
    out["mismatch_draw"] = "uniform"
    return out
