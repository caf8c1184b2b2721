"""PC-DQN: a DQN planner on DBSCAN clusters of the particle belief (Zhao et al., Information Sciences
2022, doi 10.1016/j.ins.2021.12.041), a baseline of the CIG-RL paper's Table III (env1: SR 82.3 %,
MTD 100.5; env2: 78.5 % / 112.4).

Method card.  Sources: the paper's abstract (no public code) and the CIG-RL paper (Sec. II, V-A,
Table III): a belief MDP with a particle-filter belief; DBSCAN clusters of the particles give the
policy's features; a DQN policy; random (epsilon-greedy) exploration; >99.6 % success in the paper's
own settings.  The action count, the exact features, the reward, the episode rules and the
hyperparameters are NOT public.  Per aspect: what the sources do (**Public**), what this code does
(**Ours**), and **Why**.

* **State**
    - **Public**: DBSCAN clusters of the particles are the features; which features, not public.
    - **Ours** (``encoders.DBSCANEncoder``, ``encoder="dbscan"``): DBSCAN of the particles' normalised
      (x, y) with sample weights N w_i, eps = 0.05 of the area (3 m on env1), min_samples = 30; for the
      K = 3 heaviest clusters the weighted centroid (x, y), the spread sqrt(var x + var y) on a log
      scale and the weight share, then the number of clusters / 10 and the noise share, zero-padded:
      14 belief values + the agent position = 16 inputs in [0, 1].  The kernel (``belief/dbscan.py``)
      gives scikit-learn's labels, at ~30x its speed.
    - **Why**: the weights make a particle count by its posterior weight (plain DBSCAN just after a
      resampling); with min_samples 30 a flat 2000-particle prior is noise and a region twice as dense
      is a cluster; per cluster, where it is, how wide and how heavy is what the policy needs to
      choose between modes.
* **Actions**
    - **Public**: a DQN, so a discrete set; the count is not public.
    - **Ours**: ``DiscreteHeadings(8)``, headings 2 pi k / 8 (the four axes and the diagonals), the
      env's fixed 2 m step.  ``headings_<n>`` varies it.
    - **Why**: 4 headings would make every approach off an axis a staircase (up to sqrt 2 more steps
      to the estimate), 8 keep any straight-line approach within 22.5 degrees of a heading, and more
      would grow the Q-head without a clear gain for a 2 m step.
* **Reward**
    - **Public**: not public.
    - **Ours**: the shared CIG-RL extrinsic reward (``common/rewards.py``,
      ``aligned_shared_reward``): 30 I(p_{t+1}) minus the variance-weighted distance to the estimate,
      +10 on a successful convergence, -5 for a move out of the area (Boundary rule).
      ``info_only`` drops the distance term; ``mi_x<k>`` weights I by k (``mi_x1``: Eq. 19 as
      written).
    - **Why**: one shared reward makes the Table III comparison one of methods (belief features,
      learner, exploration) rather than of rewards; its information term is what information-driven
      DRL planners reward, and its distance term, with the success bonus, is the step cost that ends
      the search.
    - **Audit** (docs/learned_planners.md, section 3): with I at weight 1 this
      reward pays ``head_to_estimate`` more than Infotaxis (discounted, env1 -31.1 [-37.9, -24.7],
      env2 -28.3 [-34.0, -22.9]).  PC-DQN's reward is not public, so the weight of I is a reading the
      source leaves open; at 10 they do not separate (env1 -4.7 [-16.7, +6.4], env2 +3.9 [-5.1,
      +12.9]); at 30 Infotaxis out-scores ``head_to_estimate`` (env1 +53.9 [+27.1, +81.1],
      env2 +75.4 [+52.5, +97.2]), which out-scores random (+246.8, +199.5), so 30 is the default,
      chosen on the audit's validation scenarios.
* **Goal test**
    - **Public**: not public.  The CIG-RL paper (Sec. V-A) ends every algorithm's episode at 300 steps
      or when the particle filter's std falls below 0.1, success within 3 m in training and 1 m in
      evaluation.
    - **Ours**: no goal test of its own.  Training: the env ends an episode when sqrt(tr Cov(x, y))
      < 0.1 m (the preset's ``position_std_m`` rule), +10 when the estimate is then within the
      training success radius (3 m), or at 300 steps.  Evaluation: the runner's rule ("converged"),
      success = estimate within 1 m.
    - **Why**: the paper's rules, with its unitless std read in metres (``docs/conventions.md``,
      section 1: the only reading consistent with its SR); one rule for every row of a table.
* **Boundary rule**
    - **Public**: not public (the CIG-RL paper's Eq. 20 pays -5 "outside search boundary" and does not
      say whether the move is made or the episode ends).
    - **Ours**: the protocol's one rule (``env_rules.boundary = "clip"``, ``common/env_rules.py``):
      the position is clipped at the edge and the move counts, in training and in evaluation (the
      checkpoint is scored under the rule it trained with); the training env pays the agent's
      boundary penalty (-5) on such a move.  With the heading mask (Exploration) the agent never makes one.
    - **Why**: one rule for training and evaluation, the rule of the public STE codes
      (Park's, Shi's); ending the training episode at the edge made leaving an escape from the
      negative step rewards (a first training with that rule learned to leave within ~6 steps;
      ``common/rewards.py``), and the mask keeps a clipped move from being an action the Q-network
      must learn to avoid.
* **Exploration**
    - **Public**: random, epsilon-greedy; the schedule is not public.
    - **Ours** (the training protocol, ``common/dqn.py``): SB3's DQN with uniform random actions for the
      profile's warm-up (``learning_starts``, 5,000 env steps at ``short``), then epsilon linear from
      1.0 to 0.05 over the first 50,000 env steps (``exploration_steps``, the same at every profile: a
      third of ``short``, about 170 episodes), 0.05 after; every exploratory and greedy action is drawn
      only from the headings that stay inside (``mask_infeasible``, ``common/masking.py``); greedy
      (masked) in evaluation.
    - **Why**: SB3's epsilon-greedy, the schedule being unknown; over a share of the run (SB3's 10 %)
      exploration ended after ~50 of ~500 ``short`` episodes, so the protocol fixes it in env steps.
* **Learner**: stable-baselines3's DQN (an online and a target network with a hard target update, Huber
  loss, epsilon-greedy; ``common/dqn.py``, the setting of all four DQN baselines).  Its target is the
  plain max over the target network, not Double DQN's (the online network choosing the action); PC-DQN's
  paper says "DQN" and gives no more, so plain DQN it is.
  Network FC 256 -> 64, the CIG-RL Table II size, so the learned baselines differ in method rather
  than in capacity.  Not public, SB3's defaults kept: lr 1e-4, one gradient step every 4 env steps,
  Huber loss, gradient clip 10, the epsilon schedule above.
  One change from SB3: the target network is copied every 1,000 env steps, not 10,000 (a default
  for Atari's 10M steps; the ``short`` profile's 150,000 steps would copy it only 15 times).
  Buffer, batch and warm-up come from the training profile, as for every agent.
* **Training**: the shared loop (TRAIN-branch scenarios, the env's rules above), like every learned
  agent.

* **Information state** (the labelled variant ``info_obs``; not the method's state)
    - **What it changes**: the state above plus, for each of its 8 headings, the expected information of
      the next reading there divided by the largest, I(p_k) / I_max (Infotaxis's kernels and reading grid,
      ``common/information_state.py``; 0 for a move that leaves the area), and I_max / log 50: 9 more
      inputs (16 -> 25).  Reward, learner, exploration and episode rules are unchanged, so the reward
      audit stands.
    - **Why**: the same for every agent, stated once in ``common/information_state.py``.

Variants: ``default``; ``info_obs`` (the information state above); ``info_only`` (step reward 30
I(p_{t+1}) alone); ``mi_x<k>`` (I weighted k in place of 30); ``headings_<n>`` (n headings); ``eps_<x>``
(DBSCAN eps, normalised); ``min_samples_<x>``; composable with ``+``.

Version history:

* Before the training protocol (``docs/learned_planners.md``, section 1; checkpoints whose manifest has
  no ``env_rules``): the refusal at the boundary (the agent stays, senses again, gets the penalty;
  scored under ``out_of_area``), epsilon decayed over 10 % of the run (15,000 steps at ``short``) and no
  heading mask (the fields' ``when_absent``).
* The weight of I was 1 (Eq. 19 as written) until the reward audit chose 30; that reading is the
  labelled variant ``mi_x1``, its checkpoints relabelled, not retrained (``scripts/relabel_training.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .common.dqn import DQNPlanner, DQNSettings, check_dqn_config
from .common.encoders import BeliefEncoder, DBSCANEncoder
from .common.rewards import RewardConfig, aligned_shared_reward


@dataclass(frozen=True)
class PCDQNConfig(DQNSettings):
    """Hyperparameters of PC-DQN (none is public; the module docstring says where each comes from).

    The first fields, ``n_headings`` to ``exploration_final_eps``, are the DQN learner's
    (``common.dqn.DQNSettings``, this card's values).

    Attributes:
        encoder: belief encoder; ``dbscan`` (the PC-DQN state) or another of ``encoders.ENCODERS``.
        dbscan_clusters: K, the clusters fed to the policy (the heaviest ones).
        dbscan_eps: DBSCAN radius in normalised coordinates (x / Lx, y / Ly).
        dbscan_min_samples: DBSCAN core threshold, in particles of weight 1 / N (a core point has at
            least min_samples / N of the posterior weight within eps).
        reward: the training env's reward pieces (default ``rewards.aligned_shared_reward``: CIG-RL's
            Eq. 19-20 with I weighted 30).
    """

    encoder: str = "dbscan"
    dbscan_clusters: int = 3
    dbscan_eps: float = 0.05
    dbscan_min_samples: float = 30.0
    reward: RewardConfig = field(default_factory=aligned_shared_reward)

    def __post_init__(self) -> None:
        check_dqn_config(self)
        if not (isinstance(self.dbscan_clusters, int) and self.dbscan_clusters >= 1):
            raise ValueError(f"dbscan_clusters={self.dbscan_clusters!r} must be an integer >= 1")
        for name in ("dbscan_eps", "dbscan_min_samples"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}={value!r} must be a finite number > 0")


class PCDQN(DQNPlanner):
    """The PC-DQN planner: a trained DQN's greedy heading on the DBSCAN belief state."""

    name = "pc_dqn"
    config_class = PCDQNConfig
    VARIANTS = {"default": {}, "info_only": {"reward": {"distance": False}},
                "info_obs": {"info_obs": True}}  # info_obs: not the paper's state (method card)
    PARAMETRIC_VARIANTS = {
        "headings": ("n_headings",),
        "eps": ("dbscan_eps",),
        "min_samples": ("dbscan_min_samples",),
        "mi_x<x>": ("reward", "information_weight"),
    }
    cfg: PCDQNConfig

    def make_encoder(self) -> BeliefEncoder:
        cfg = self.cfg
        if cfg.encoder == "dbscan":
            return DBSCANEncoder(cfg.dbscan_clusters, cfg.dbscan_eps, cfg.dbscan_min_samples)
        return super().make_encoder()
