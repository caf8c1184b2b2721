"""Reward pieces of CIG-RL (paper Sec. IV-C, Eq. 16-20), each a small pure function of the belief.

The extrinsic reward of one step (Eq. 20):

* +``success_bonus`` (10) when the filter converges with its estimate within the training success
  radius (3 m),
* ``out_of_area_penalty`` (-5) when the chosen move would leave the search area (the move is refused:
  the agent stays, senses again, and the episode goes on; see below),
* otherwise the active perception reward of Eq. 19:
  ``r_step = I(p_{t+1}) - d_t / sqrt(max(tr Cov_n(theta), floor))`` with floor = (0.1)^2.

Reconstruction choices (the paper leaves them open; recorded in the CIG-RL method card):

* **When each term is evaluated.**  I(p_{t+1}) is the expected information gain of the chosen move
  under the belief *before* the new reading (it is an expectation over that reading, Eq. 16).  The
  distance and the variance are taken *after* the move and the filter update, d = |p_{t+1} - p_hat|
  with the updated estimate, so that the penalty depends on the action just taken.
* **A move out of the area does not end a training episode.**  Sec. V-A lists only convergence and
  the 300-step limit as the ends of a simulation, and Eq. 20 gives -5 for a move outside the boundary.
  Ending the episode there (the evaluation runner's rule) makes leaving the area an escape from the
  negative step rewards: our first training with that rule learned to leave within ~6 steps (SR 0 %
  after 65k env steps on env1 and env2).  So by default the move is refused, the agent stays and
  senses again at its position (one step of the budget), and the reward is -5.
  ``out_of_area_ends_episode=True`` restores the terminating rule.
* **Units of d.**  Eq. 19 normalises each dimension of theta "to address the unit inconsistency";
  we take d in the same normalised coordinates (x / Lx, y / Ly), so d/sqrt(tr) is dimensionless.
  ``distance_units="metres"`` gives the literal metres instead.

**Scale** (a study arm, not in the paper): ``scale`` multiplies the whole extrinsic reward of a step
(step reward, success bonus and out-of-area penalty alike); 1 by default (unchanged, bit for bit).

**Information weight** (for CIG-RL a study arm and a labelled variant: Eq. 19 weighs I and the distance
term alike): ``information_weight`` multiplies I(p_{t+1}) in the step reward; 1 by default (bit for
bit), 30 in PC-DQN's and AID-RL's defaults (``aligned_shared_reward``), 10 in GMM IG-RL's.
Why: I averages 0.05-0.10 nats per step while the weighted distance term is 0.2-0.9 (measured on the
committed ``short`` trainings), so the step reward of Eq. 19 is mostly "approach the estimate", the
behaviour of the ``head_to_estimate`` floor that the ``short`` policies match.

Ablations (Table IV) switch pieces off: ``information=False`` drops I, ``distance=False`` drops the
distance term, ``variance_adaptive=False`` replaces 1/sqrt(tr) by 1 (w/o particle-filter variance).

**Information kind** (``information_kind``; ``"mi"`` by default, Eq. 16 as above, bit for bit): ``"gmm_ig"``
replaces I(p_{t+1}) by the GMM information gain of GMM IG-RL (Lee et al. 2025, the CIG-RL paper's
[16]; its formulas are not public, this is our reconstruction): the realised drop of the entropy of the
belief's Gaussian-mixture fit over the step, ``IG_t = H(g_t) - H(g_{t+1})`` (``gmm_information_gain``),
with H(g) = -sum_i w_i log g(u_i), the weighted mean log-likelihood of the particles under their own
fit (``gmm_entropy``).  The fits are the observation encoder's (``encoders.GMMBeliefEncoder.last_fit``,
the warm-started njit EM of ``belief/gmm.py``), so the term costs no second fit and no MI grid.  Why
realised rather than expected: E_z[H_t - H_{t+1}] is the mutual information of Eq. 16 (for exact
entropies), so the realised gain is a one-reading sample of it, and Q-learning averages over readings.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ...belief.gmm import GMMFit
from ...belief.information import mutual_information
from ...belief.view import BeliefView
from ...config_records import recorded_field
from ...planner import Task

#: The choices of ``RewardConfig.information_kind``: Eq. 16's expected MI, or the realised GMM information gain.
INFORMATION_KINDS: tuple[str, ...] = ("mi", "gmm_ig")


@dataclass(frozen=True)
class RewardConfig:
    """Which pieces make up the extrinsic reward and their constants (Eq. 19-20).

    Attributes:
        information: include I(p_{t+1}) (nats).
        distance: include the distance term.
        variance_adaptive: weight the distance by 1/sqrt(max(tr Cov_n, trace_floor)) (Eq. 19); when
            False the weight is 1 (the "w/o particle filter variance" ablation).
        trace_floor: lower clip of the normalised trace, (0.1)^2 in the paper.
        distance_units: "normalised" (x / Lx, y / Ly; default) or "metres".
        success_bonus: reward on a successful convergence (+10).
        out_of_area_penalty: reward for a move that would leave the area (-5).
        out_of_area_ends_episode: end the training episode on such a move (False: refuse the move,
            stay, sense again, go on; see the module docstring for why).
        mi_cells: reading cells of the MI grid (the core's default grid, as Infotaxis uses).
        scale: factor on the whole extrinsic reward of Eq. 20 (step reward, +10, -5); > 0, default 1.
            Why: with eta = 5 and r_a ~ 0.4 the curiosity term and the extrinsic reward are of one
            size, and SAC's entropy term (target -1, coefficient from 1) is another: the relative
            scale of the three decides what the critic learns, and the paper does not fix it.
            ``reward_x<k>`` variants of CIG-RL (``reward_x0.1``).  Recorded only when set.
        information_weight: factor on I(p_{t+1}) in the step reward (Eq. 19 has 1); >= 0.  For CIG-RL
            NOT the paper's reward when set: a labelled variant (``mi_x<k>``, e.g. ``mi_x10``).  PC-DQN's
            and AID-RL's defaults set 30 and GMM IG-RL's 10 (their papers publish no weights: the
            audit's aligned readings, ``aligned_shared_reward``).  Recorded only when set.
        information_kind: what the information term is (``INFORMATION_KINDS``): ``"mi"`` (default), I(p_{t+1})
            of Eq. 16, the expected information gain of the move under the particle belief before the
            reading; ``"gmm_ig"``, the realised GMM information gain H(g_t) - H(g_{t+1}) of the step
            (nats; ``gmm_information_gain``; GMM IG-RL's reward, see the module docstring), which needs
            an encoder that fits a GMM (``encoders.GMMBeliefEncoder``, ``check_information_source``).
            Recorded only when set.
    """

    information: bool = True
    distance: bool = True
    variance_adaptive: bool = True
    trace_floor: float = 0.01
    distance_units: str = "normalised"
    success_bonus: float = 10.0
    out_of_area_penalty: float = -5.0
    out_of_area_ends_episode: bool = False
    mi_cells: int = 50
    scale: float = recorded_field(1.0, omit_at_default=True)
    information_weight: float = recorded_field(1.0, omit_at_default=True)
    information_kind: str = recorded_field("mi", omit_at_default=True)

    def __post_init__(self) -> None:
        if self.distance_units not in ("normalised", "metres"):
            raise ValueError(f"distance_units={self.distance_units!r} must be 'normalised' or 'metres'")
        if not self.trace_floor > 0:
            raise ValueError(f"trace_floor={self.trace_floor} must be > 0 (the paper clips at 0.1^2)")
        if not (self.scale > 0 and math.isfinite(self.scale)):
            raise ValueError(f"reward scale={self.scale} must be a finite number > 0")
        if not (self.information_weight >= 0 and math.isfinite(self.information_weight)):
            raise ValueError(f"information_weight={self.information_weight} must be a finite number >= 0")
        if self.information_kind not in INFORMATION_KINDS:
            raise ValueError(f"information_kind={self.information_kind!r}: choose one of "
                             f"{', '.join(INFORMATION_KINDS)}")

    def to_dict(self) -> dict:
        return asdict(self)


#: The weight of I(p_{t+1}) in the extrinsic reward of PC-DQN and AID-RL (the reward audit,
#: docs/learned_planners.md section 3).  Their
#: papers publish no reward, so they get CIG-RL's (Eq. 19-20) and the weight of I is a reading their
#: sources leave open.  The reward audit (docs/learned_planners.md, section 3; 60 validation scenarios)
#: ranks Infotaxis > head_to_estimate > random_heading, intervals apart, at 30 on env1 and env2 for
#: both agents; not at 1 (head_to_estimate first by 27-31 discounted points) and not at 10 (Infotaxis
#: minus head_to_estimate between -4.7 and +4.8, every interval across zero).  CIG-RL keeps Eq. 19's
#: weight 1: its paper states it.
ALIGNED_INFORMATION_WEIGHT = 30.0


def aligned_shared_reward() -> RewardConfig:
    """PC-DQN's and AID-RL's default reward: CIG-RL's Eq. 19-20 with I weighted
    ``ALIGNED_INFORMATION_WEIGHT``.  The former default (weight 1, Eq. 19 as written) is their
    variant ``mi_x1``."""
    return RewardConfig(information_weight=ALIGNED_INFORMATION_WEIGHT)


def information_term(belief: BeliefView, next_position, task: Task, n_cells: int = 50) -> float:
    """I(p_{t+1}) of paper Eq. 16: mutual information (nats) between the source term and the reading
    at ``next_position`` (2,), under ``belief`` (the belief before that reading).  Reuses the core's
    ``mutual_information``, the function Infotaxis maximises."""
    cand = np.asarray(next_position, dtype=np.float64).reshape(1, 2)
    return float(mutual_information(belief, cand, task.plume, task.sensor, n_cells=n_cells)[0])


def gmm_entropy(fit: GMMFit) -> float:
    """H(g) of a belief's Gaussian-mixture fit (nats, in the fit's normalised coordinates u): the
    resubstitution estimate -sum_i w_i log g(u_i) over the weighted particles the fit was made on,
    i.e. ``-fit.log_likelihood``, which the EM kernel (``belief.gmm.fit_weighted_gmm``) computes anyway.

    Why this estimate: a mixture's entropy has no closed form; the particles are draws from the belief
    the mixture approximates, so their mean log-density is the usual plug-in estimate, and unlike the
    closed-form upper bound sum_l pi_l (-log pi_l + log sqrt((2 pi e)^D |Sigma_l|)) it does not count
    overlapping components twice.  In the units of theta it is H + log(Lx Ly (q_max - q_min)), a
    constant that cancels in ``gmm_information_gain``.
    """
    return -float(fit.log_likelihood)


def gmm_information_gain(before: GMMFit, after: GMMFit) -> float:
    """IG_t = H(g_t) - H(g_{t+1}) (nats): the realised drop of the GMM entropy (``gmm_entropy``) from the
    fit of the belief before a step's reading (``before``) to the fit after it (``after``); the
    information term of ``information_kind="gmm_ig"`` (GMM IG-RL; module docstring).

    Positive when the reading (and the filter's update) concentrated the belief, negative when it
    spread it (a surprising reading, or a resampling's jitter).  Both fits must be in the same
    normalised coordinates (one encoder's consecutive fits are).  Known bias: the encoder's EM is
    warm-started and capped (5 iterations), so part of a step's gain can be EM still converging on a
    belief that barely changed; over an episode the terms telescope to H(g_0) - H(g_T), so the lag
    moves reward between the steps of an episode rather than adding to it.
    """
    return gmm_entropy(before) - gmm_entropy(after)


def check_information_source(cfg: RewardConfig, encoder) -> None:
    """Refuse a reward whose information term the training env cannot compute: ``gmm_ig`` needs an
    encoder that fits a GMM each step (one with ``last_fit``, ``encoders.GMMBeliefEncoder``).

    Raises:
        ValueError: one line naming the encoder and the choices.
    """
    if cfg.information and cfg.information_kind == "gmm_ig" and not hasattr(encoder, "last_fit"):
        raise ValueError(f"information_kind='gmm_ig' needs the 'gmm' encoder (it reuses the encoder's GMM fit), "
                         f"not {getattr(encoder, 'name', type(encoder).__name__)!r}; or use information_kind='mi'")


def adaptive_weight(trace: float, floor: float = 0.01) -> float:
    """1 / sqrt(max(trace, floor)): the variance-adaptive weight of the distance term (Eq. 19);
    ``trace`` is ``BeliefView.normalised_trace``.

    Small while the belief is uncertain (information dominates), up to 1/0.1 = 10 once it has
    converged (approaching the estimate dominates)."""
    return 1.0 / math.sqrt(max(float(trace), floor))


def distance_term(position, estimate, task: Task, units: str = "normalised") -> float:
    """d = |p - p_hat| (Eq. 17) between ``position`` and the estimate (both (2,), m), in normalised
    coordinates (x / Lx, y / Ly) or in metres."""
    dx = float(position[0]) - float(estimate[0])
    dy = float(position[1]) - float(estimate[1])
    if units == "metres":
        return math.hypot(dx, dy)
    x0, x1, y0, y1 = task.area
    return math.hypot(dx / (x1 - x0), dy / (y1 - y0))


def step_terms(mi: float, distance: float, weight: float, cfg: RewardConfig) -> dict[str, float]:
    """The pieces of ``step_reward`` times the reward scale, by name (``information``: I times its
    weight; ``distance``: minus the weighted distance), the pieces the config switches off left out; they
    sum to ``step_reward(...) * cfg.scale`` up to rounding (what ``ste-bench audit`` reports)."""
    terms = {}
    if cfg.information:
        terms["information"] = cfg.information_weight * mi * cfg.scale
    if cfg.distance:
        terms["distance"] = -(weight if cfg.variance_adaptive else 1.0) * distance * cfg.scale
    return terms


def step_reward(mi: float, distance: float, weight: float, cfg: RewardConfig) -> float:
    """r_step of Eq. 19 from its pieces, with the pieces the config switches off removed (and I times
    ``information_weight``: 1.0 * I is I exactly, so the default is Eq. 19 bit for bit)."""
    r = cfg.information_weight * mi if cfg.information else 0.0
    if cfg.distance:
        r -= (weight if cfg.variance_adaptive else 1.0) * distance
    return r
