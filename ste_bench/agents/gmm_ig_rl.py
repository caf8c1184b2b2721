"""GMM IG-RL: a DQN planner with GMM belief features and a GMM information-gain reward (Lee, Jang, Park,
Oh, "Enhanced reward function design for source term estimation based on deep reinforcement learning",
IEEE Access 13:87777-87792, 2025, doi 10.1109/ACCESS.2025.3569827), the CIG-RL paper's [16] and a
baseline of its Table III (env1: SR 91.6 %, MTD 95.8 m; env2: 86.0 % / 100.4 m).

Method card.  Sources (no public code): the paper's abstract and the CIG-RL paper (Sec. II, IV-C, V-A
and Table III): a particle-filter belief; a deep Q-network; the paper reviews penalty-, distance-,
concentration- and entropy-based rewards and proposes a GMM-variance and a GMM information-gain
reward, "GMM information gain rewards that reduce current belief uncertainty"; the CIG-RL paper (Sec.
IV-C, "Unlike [16] ...") says it combines the information term with a distance term WITHOUT CIG-RL's
variance-adaptive weight 1/sqrt(tr Cov).  Same lab as MVG-RDDPG and CIG-RL, so very probably the same
environment (gym_ste_v2, 60 m area) with discrete headings and GMM features (not confirmed).  NOT public: the
formulas, the state, the action count, the episode rules, the network and the hyperparameters.  Per
aspect: what the sources do (**Public**), what this code does (**Ours**), and **Why**.

* **State**
    - **Public**: GMM features of the particle belief (the method's name); which ones, not public.
    - **Ours** (``encoders.GMMBeliefEncoder``, the CIG-RL state of its Eq. 14-15): a weighted GMM with
      L = 3 components over theta = (x, y, q) by the shared njit EM (``belief/gmm.py``, warm-started, 5
      iterations), per component mean (3), std (3) and weight, heaviest first; the particle mean; the
      agent position: 26 inputs in [0, 1].  ``gmm_xy`` fits (x, y) only (the GMM features of the lab's
      MVG-RDDPG, q left out; 19 inputs).
    - **Why**: the lab's next paper (CIG-RL) feeds this one, so the two differ in learner and reward,
      not in state.
* **Actions**
    - **Public**: discrete headings (a DQN); the count is not public.
    - **Ours**: ``DiscreteHeadings(8)``, headings 2 pi k / 8 (k = 0..7: east, north-east, north, ...,
      counter-clockwise from +x), the env's fixed 2 m step.  ``headings_<n>`` varies it.
    - **Why**: the lab's own discrete planners (gym_ste_v2's Infotaxis / Entrotaxis) offer 4, 8 or 16;
      8 keeps every straight-line approach within 22.5 degrees of a heading (4 would make an off-axis
      approach a staircase, up to sqrt 2 longer) and is PC-DQN's choice.
* **Reward**
    - **Public**: a GMM information-gain reward and a distance term without the variance weight;
      formulas not public.
    - **Ours** (``common/rewards.py``, Eq. 19-20 of CIG-RL with three options set): ``r_step = 10 IG_t - d_t``
      with IG_t = H(g_t) - H(g_{t+1}) (``information_kind="gmm_ig"``), the realised drop of the entropy
      of the belief's GMM over the step's reading, H(g) = -sum_i w_i log g(u_i) over the weighted
      particles (nats; the fits are the state encoder's, so no second EM and no MI grid), and
      d_t = |p_{t+1} - p_hat_{t+1}| in normalised coordinates with weight 1 (``variance_adaptive=False``);
      the gain weighted 10 against it (``information_weight=10``, the Audit's aligned reading); +10 on a
      successful convergence, -5 for a move out of the area (Boundary rule).  The paper's GMM-variance
      reward is not reconstructed (Table III's row is the IG one).
    - **Why**: "rewards that reduce current belief uncertainty" is the entropy drop the reading caused;
      its expectation over the reading is the mutual information of CIG-RL's Eq. 16 (for exact
      entropies), so it is a one-reading sample of that term and the Q-learning averages it.  The
      GMM's entropy, because the name says the gain is measured on the GMM; the plug-in estimate over
      the particles treats well-separated and overlapping components alike, where the closed-form
      upper bound counts an overlap twice.  Bias: the warm-started EM may still be converging, so part
      of a step's gain can be EM progress; the terms telescope to H(g_0) - H(g_T) over an episode, so
      the lag moves reward between steps rather than adding to it.
    - **Audit** (docs/learned_planners.md, section 3): with the gain at weight 1
      ``head_to_estimate`` out-scores Infotaxis (discounted, env1 -6.0 [-8.5, -3.1], env2 -5.3
      [-8.3, -2.3]); at weight 10, a reading the sources leave open (they publish no formula and no
      weight), Infotaxis out-scores it (env1 +18.7 [+7.4, +31.0], env2 +29.3 [+17.9, +40.7]) and it
      out-scores random (+82.1, +71.1), intervals apart.  So weight 10 is the default (chosen on the
      audit's validation scenarios).
* **Goal test**
    - **Public**: not public; the CIG-RL paper (Sec. V-A) ends every algorithm's episode at 300 steps
      or a particle-filter std below 0.1, success within 3 m in training and 1 m in evaluation.
    - **Ours**: none of its own.  Training: the env's rule (sqrt(tr Cov(x, y)) < 0.1 m, +10 within
      the 3 m training radius; or 300 steps).  Evaluation: the runner's (``converged``, success within
      1 m).
    - **Why**: the paper's rules, read as PC-DQN's card says; one rule for every row of a table.
* **Boundary rule**
    - **Public**: not public (if it is the lab's gym_ste_v2, not confirmed: the position clipped at the
      edge with no penalty, as in MVG-RDDPG's env).
    - **Ours**: the protocol's one rule (``env_rules.boundary = "clip"``, ``common/env_rules.py``):
      the position is clipped at the edge and the move counts, in training and in evaluation (the
      checkpoint is scored under the rule it trained with); the training env pays the agent's
      boundary penalty (-5) on such a move.  With the heading mask (Exploration) the agent never makes one.
    - **Why**: as PC-DQN's (``pc_dqn.py``): one rule for training and evaluation, the public codes'.
* **Exploration**
    - **Public**: not public; the CIG-RL paper (Sec. II) says it relies "primarily on uncertainty
      reduction without an effective exploration".
    - **Ours** (the training protocol, ``common/dqn.py``): SB3's DQN with uniform random actions for the
      profile's warm-up (``learning_starts``, 5,000 env steps at ``short``), then epsilon linear from
      1.0 to 0.05 over the first 50,000 env steps (``exploration_steps``, the same at every profile: a
      third of ``short``, about 170 episodes), 0.05 after; every exploratory and greedy action is drawn
      only from the headings that stay inside (``mask_infeasible``, ``common/masking.py``); greedy
      (masked) in evaluation.
    - **Why**: as PC-DQN's; the information-gain reward, not the exploration, is the method.
* **Learner**: stable-baselines3's DQN with PC-DQN's settings (``common/dqn.py``): FC 256 -> 64 (the
  CIG-RL Table II size), lr 1e-4, one gradient step every 4 env steps, target copy every 1,000 env
  steps, the epsilon schedule above; buffer, batch and warm-up from the training profile.  Why: none is
  public, and one DQN setting for the DQN baselines makes their comparison one of state and reward.
* **Training**: the shared loop (TRAIN-branch scenarios, the env's rules above), like every learned
  agent.

* **Information state** (the labelled variant ``info_obs``; not the method's state)
    - **What it changes**: the state above plus, for each of its 8 headings, the expected information of
      the next reading there divided by the largest, I(p_k) / I_max (Infotaxis's kernels and reading grid,
      ``common/information_state.py``; 0 for a move that leaves the area), and I_max / log 50: 9 more
      inputs (26 -> 35).  Reward, learner, exploration and episode rules are unchanged, so the reward
      audit stands.
    - **Why**: the same for every agent, stated once in ``common/information_state.py``.

Variants: ``default``; ``info_obs`` (the information state above); ``mi`` (the expected MI of CIG-RL's Eq.
16 over the particle belief in place of the GMM gain, at Eq. 19's weight 1: CIG-RL's ``wo_pf_variance``
reward on this DQN); ``variance_adaptive`` (CIG-RL's weight 1/sqrt(max(tr Cov_n, 0.01)) on d: the one
difference Sec. IV-C names); ``info_only`` (10 IG_t alone); ``gmm_xy`` (GMM over (x, y));
``headings_<n>``; ``components_<n>`` (L); ``ig_x<k>`` (IG_t times k in place of 10); composable with ``+``.

Version history:

* Before the training protocol (``docs/learned_planners.md``, section 1; checkpoints whose manifest has
  no ``env_rules``): the refusal at the boundary (the agent stays, senses again, gets the penalty;
  scored under ``out_of_area``), epsilon decayed over 10 % of the run (15,000 steps at ``short``) and no
  heading mask (the fields' ``when_absent``).
* The gain's weight was 1 until the reward audit chose 10; that reading is the labelled variant
  ``ig_x1``, its checkpoints relabelled, not retrained (``scripts/relabel_training.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .common.dqn import DQNPlanner, DQNSettings, check_dqn_config
from .common.encoders import GMM_DIMS, BeliefEncoder, GMMBeliefEncoder, GMMFeatures
from .common.rewards import RewardConfig

#: The weight of the GMM information gain against the distance term: the reading the audit aligns
#: (module docstring, Reward).  Weight 1, the default until the training protocol, is the variant ``ig_x1``.
INFORMATION_WEIGHT = 10.0


def _gmm_ig_reward() -> RewardConfig:
    """GMM IG-RL's step reward: the realised GMM information gain, weighted ``INFORMATION_WEIGHT``,
    minus the unweighted distance."""
    return RewardConfig(information_kind="gmm_ig", variance_adaptive=False, information_weight=INFORMATION_WEIGHT)


@dataclass(frozen=True)
class GMMIGRLConfig(DQNSettings):
    """Hyperparameters of GMM IG-RL (none is public; the module docstring says where each comes from).

    The first fields, ``n_headings`` to ``exploration_final_eps``, are the DQN learner's
    (``common.dqn.DQNSettings``: PC-DQN's values).

    Attributes:
        encoder: belief encoder; ``gmm`` (needed by the GMM information gain) or, with
            ``reward.information_kind="mi"``, another of ``encoders.ENCODERS``.
        gmm_components: L, the mixture components (3).
        gmm_iters: warm-started EM iterations per step (5).
        gmm_dims: the parameters the mixture is fitted over (``encoders.GMM_DIMS``): ``"xyq"``
            (theta = (x, y, q), 26 inputs for L = 3) or ``"xy"`` (19 inputs).
        gmm_features: optional GMM state features (``encoders.GMMFeatures``; all off).
        reward: the training env's reward pieces (default: ``information_kind="gmm_ig"``,
            ``variance_adaptive=False``, ``information_weight=10``; the rest CIG-RL's: +10, -5,
            normalised distance).
    """

    encoder: str = "gmm"
    gmm_components: int = 3
    gmm_iters: int = 5
    gmm_dims: str = "xyq"
    gmm_features: GMMFeatures = field(default_factory=GMMFeatures)
    reward: RewardConfig = field(default_factory=_gmm_ig_reward)

    def __post_init__(self) -> None:
        check_dqn_config(self)
        if self.gmm_components < 1 or self.gmm_iters < 1:
            raise ValueError(f"gmm_components={self.gmm_components} and gmm_iters={self.gmm_iters} must be >= 1")
        if self.gmm_dims not in GMM_DIMS:
            raise ValueError(f"gmm_dims={self.gmm_dims!r}: choose one of {', '.join(GMM_DIMS)}")
        if self.encoder != "gmm" and (self.gmm_features != GMMFeatures() or self.gmm_dims != "xyq"):
            raise ValueError(f"gmm_features and gmm_dims need encoder='gmm', not {self.encoder!r}")
        r = self.reward
        if self.encoder != "gmm" and r.information and r.information_kind == "gmm_ig":
            raise ValueError(f"reward.information_kind='gmm_ig' needs encoder='gmm' (it reuses the state's GMM "
                             f"fit), not {self.encoder!r}; or set reward.information_kind='mi'")


class GMMIGRL(DQNPlanner):
    """The GMM IG-RL planner: a trained DQN's greedy heading on the GMM belief state."""

    name = "gmm_ig_rl"
    config_class = GMMIGRLConfig
    VARIANTS = {
        "default": {},
        "mi": {"reward": {"information_kind": "mi", "information_weight": 1.0}},  # CIG-RL's I, at Eq. 19's weight
        "variance_adaptive": {"reward": {"variance_adaptive": True}},
        "info_only": {"reward": {"distance": False}},
        "gmm_xy": {"gmm_dims": "xy"},
        "info_obs": {"info_obs": True},  # not the paper's state: each heading's expected information added
    }
    PARAMETRIC_VARIANTS = {
        "headings": ("n_headings",),
        "components": ("gmm_components",),
        "ig_x<x>": ("reward", "information_weight"),
    }
    cfg: GMMIGRLConfig

    def make_encoder(self) -> BeliefEncoder:
        cfg = self.cfg
        if cfg.encoder == "gmm":
            return GMMBeliefEncoder(cfg.gmm_components, cfg.gmm_iters, cfg.gmm_features, dims=cfg.gmm_dims)
        return super().make_encoder()
