"""CIG-RL: curiosity-driven information-guided reinforcement learning (the paper, Sec. IV).

Method card.  The source is the paper (Sec. IV, V-A, Tables I-II); there is no public code.  Per
aspect: what the paper gives (**Public**), what this code does (**Ours**), and **Why**.

* **State**
    - **Public** (Eq. 14-15): a GMM with L = 3 components over theta = (x, y, q), its means, covariance
      diagonals and weights, the components "consistently ordered", plus the mean of all particles and
      the agent position.
    - **Ours** (``common/encoders.py``, ``GMMBeliefEncoder``): a weighted GMM fit (warm-started, 5 EM
      iterations: ours), components ordered by weight, the component stds rather than variances, all
      normalised to [0, 1] over the area and the q prior: 26 inputs.  The study arms ``log_std``,
      ``relative`` and ``prev_move`` change or add features (``prev_move`` is NOT the paper's state).
    - **Why**: stds carry the same information on the scale of the means (a variance of 0.09 looks
      nearly constant to an MLP); ordering by weight removes label switching between steps.
* **Actions**
    - **Public** (Sec. IV-A, V-A): the heading a_t, the step fixed at 2 m; a_t's range is not given.
    - **Ours**: a in [-1, 1], heading a pi (``ContinuousHeading``), the env's fixed 2 m step.
    - **Why**: SAC's squashed Gaussian gives [-1, 1], and a pi covers every heading once.
* **Reward**
    - **Public** (Eq. 16-20): I(p_{t+1}) - d_t / sqrt(tr Cov(theta_t)) per step, each dimension of
      theta normalised and the trace clipped at (0.1)^2; +10 on finding the source; -5 outside the
      search boundary.
    - **Ours** (``common/rewards.py``): the same; d in normalised units, the distance and the variance
      taken after the move and the filter update, I before the reading (an expectation over it).
    - **Why**: ``common/rewards.py`` gives each reading's reasons (d in the normalised units that make
      d / sqrt(tr) dimensionless; a penalty that depends on the action just taken).
    - **Audit** (docs/learned_planners.md, section 3): Eq. 19-20 pay ``head_to_estimate`` more than
      Infotaxis (discounted, env1 -32.3 [-39.2, -25.9], env2 -28.5), so SAC optimising them is pulled
      toward that floor.  No reading the paper leaves open turns it (d in metres, a finer reading
      grid); weighting I by 30 does (env1 +50.2, env2 +74.6) but changes what Eq. 19 states, so it is
      the labelled variant ``mi_x<k>`` and the default stays literal.
* **Goal test**
    - **Public** (Sec. V-A): an episode ends after 300 steps or when "the standard deviation of the
      particle filter ... falls below 0.1" (no units); success within 3 m in training and within 1 m
      in evaluation.
    - **Ours**: training: the env ends an episode when sqrt(tr Cov(x, y)) < 0.1 m (the preset's
      ``position_std_m``), +10 when the estimate is then within the training success radius (3 m), or
      at 300 steps; evaluation: the runner's same rule (``converged``), success within 1 m.
    - **Why**: the metre reading is the only one consistent with the paper's SR
      (``docs/conventions.md``, section 1).
* **Boundary rule**
    - **Public**: Eq. 20 pays -5 "outside search boundary"; whether the move is made or the episode
      ends is not said, and Sec. V-A names only the step limit and convergence as ends.
    - **Ours**: the protocol's one rule (``env_rules.boundary = "clip"``,
      ``common/env_rules.py``): the position is clipped at the edge and the move counts, with Eq. 20's
      -5 in training, in training and in evaluation alike (a checkpoint is scored under the rule it
      trained with).  ``out_of_area_ends_episode=True`` (``RewardConfig``) makes the training move terminal instead.
    - **Why**: one rule for training and evaluation, the rule of the public STE codes (Park's, Shi's),
      and the paper ends an episode only at the step limit or at convergence.  A terminating rule is
      not an option: our first training with it learned to leave within ~6 steps (SR 0 % after 65k
      env steps on env1 and env2), leaving being an escape from the negative step rewards
      (``common/rewards.py``).
* **Exploration**
    - **Public** (Sec. IV-B, IV-D, Table II): SAC's entropy term with automatic tuning, plus curiosity:
      r_a = L_fwd with weight eta = 5, L_c = (1 - eps) L_fwd + eps L_inv with eps = 0.8, lr 5e-5, r_a
      computed at update time on the sampled batch, never stored ("decoupled sampling").
    - **Ours** (``cig_rl/sac.py``, ``cig_rl/curiosity.py``): SB3's SAC with automatic entropy tuning
      (coefficient from 1.0, target entropy -dim(A) = -1: SB3's, not given), SB3's uniform-random
      warm-up (the profile's ``learning_starts``, 5,000 env steps at ``short``), and the curiosity
      module as given; latent size 32 and hidden width 64 are ours (not given).  Evaluation takes the
      actor's mode (the evaluation option ``action=stochastic`` samples instead).  No schedule ends it:
      the entropy term is tuned throughout, so the training protocol's exploration in env steps (epsilon, noise)
      has nothing to change here.
    - **Why**: the paper's; where it is silent, SB3's defaults.  ``ent_init<x>`` and ``target_ent_<x>``
      study the two entropy settings it leaves open (``CIGRLConfig``).
* **Learner**: SAC (Table II: FC 256 -> 64 for actor and critics, lr 3e-4, buffer 1e6, batch 256,
  gamma 0.99, automatic entropy tuning), stable-baselines3's, extended in ``cig_rl/sac.py``.  Not
  given, SB3 defaults kept: tau 0.005, one gradient step per env step, target entropy -dim(A) = -1.
  The gradient step is SB3's ``SAC.train`` computed by fewer operations (``cig_rl/lean_sac.py``: the
  same losses to 1e-5 on the same batch and draws, fused Adam; SB3's policy classes and ``.zip``
  files), about 1.25x the env steps/s of SB3's own step (docs/performance.md).  One gradient step
  per two env steps (``grad_every2``, ~2x faster) stays a labelled variant: it has not been shown on
  three seeds of validation scenarios to lose no SR.
* **Training**: scenarios from the TRAIN branch; the env's rules above.

* **Information state** (the labelled variant ``info_obs``; not the method's state)
    - **What it changes**: the state above plus, for each of 8 evenly spaced headings (its action is any
      heading), the expected information of the next reading there divided by the largest, I(p_k) / I_max
      (Infotaxis's kernels and reading grid, ``common/information_state.py``; 0 for a move that leaves the
      area), and I_max / log 50: 9 more values in the belief part b_t (26 -> 35), which the curiosity
      module then predicts as well.  Reward, learner, exploration and episode rules are unchanged, so the
      reward audit stands.
    - **Why**: the same for every agent, stated once in ``common/information_state.py``.

Variants (Tables IV-V): ``default``, ``info_obs`` (the information state above, a labelled variant),
``wo_curiosity_active`` (no curiosity, no active reward), ``wo_curiosity``, ``wo_active_reward`` (step
reward = I(p_{t+1}) only), ``wo_pf_variance`` (distance weight 1 instead of 1/sqrt(tr Cov)),
``wo_decoupled`` (r_a stored in the buffer), and ``eta_<x>`` for any eta (the paper's sensitivity grid:
0.5, 1, 2.5, 5, 10). "w/o active reward" is our reading: the paper does not say what replaces Eq. 19 when
it is removed; we keep the mutual information term alone, the reward of information-only DRL planners.

Study arms (which unstated choices make CIG-RL learn; every one off by default, so a default training
and every committed checkpoint stay what they were, and each is recorded in a manifest only when set):

* ``reward_x<k>``: the whole extrinsic reward times k (``RewardConfig.scale``; ``reward_x0.1``).
* ``mi_x<k>``: I(p_{t+1}) times k in the step reward (``RewardConfig.information_weight``; ``mi_x10``);
  **not the paper's reward** (Eq. 19 weighs I and the distance alike): a labelled variant.
* ``log_std``, ``relative``, ``prev_move``: GMM state features (``encoders.GMMFeatures``: log-scaled
  stds; estimate minus position; the previous heading).  ``prev_move`` is NOT the paper's state
  (Eq. 14-15): a labelled variant.
* ``curiosity_fixed``: the three curiosity fixes (``CuriosityConfig``: cos/sin inverse target,
  stop-gradient forward target, normalised r_a); ``inverse_cos_sin``, ``stop_gradient_target`` and
  ``normalised_r_a``: each alone.
* ``ent_init<x>`` (``ent_init0.1``): SAC's initial entropy coefficient (``ent_coef="auto_<x>"``);
  ``target_ent_<x>`` (``target_ent_-2``): SAC's target entropy instead of -dim(A) = -1.
* ``grad_every2`` (one gradient step every 2 env steps), ``grad2`` (2 gradient steps per env step).
* ``imitate<w>`` (``imitate1``): imitation of Infotaxis (``cig_rl/imitation.py``: Infotaxis labels on
  the learner's own states, an expert warm-up, an auxiliary actor loss of weight w).  **Not the
  paper's method**: a labelled variant that measures how far SAC is from what the state allows.
  Its rows are "supervised by Infotaxis" in the tables.  Uncapped, SAC's alpha grows without bound
  under it (2e4-5e4 at 50k env steps, 6e7-9.6e7 at 150k) and the critic diverges (median Q -1.2e9),
  so the committed ``imitate1+prev_move`` checkpoints are a DAgger clone of Infotaxis, not CIG-RL plus
  a term; ``alpha_max<x>`` (``alpha_max1``) caps alpha at x (``ent_coef_max``), the repaired arm.
* ``dagger``: the imitation arm's control: the same labels and expert warm-up, the actor trained by
  behaviour cloning alone, no critic and no curiosity (``behaviour_cloning``).  Not the paper's method.
* Any of these (and the ablations) compose with ``+``: ``--variant log_std+relative+reward_x0.1``
  applies each part's overrides in order (deep merge); the name is the folder and results label.

Version history:

* Before the training protocol (``docs/learned_planners.md``, section 1; checkpoints whose manifest has
  no ``env_rules``): the refusal at the boundary (the agent stays, senses again, gets -5; scored under
  ``out_of_area``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ...config_records import recorded_field
from ..common.configs import check_learner_config
from ..common.encoders import GMMFeatures
from ..common.env_rules import EnvRules
from ..common.rewards import RewardConfig
from ..common.sb3_planner import SB3Planner
from .curiosity_config import CuriosityConfig


@dataclass(frozen=True)
class CIGRLConfig:
    """Hyperparameters of CIG-RL (Table II unless noted).

    The learner is SB3's SAC, extended in ``cig_rl/sac.py``.  The replay buffer size, batch size and
    warm-up come from the training profile (``common/profiles.py``; Table II: buffer 1e6, batch 256),
    not from this config.

    Attributes:
        net_arch: hidden layer widths, input side first, of the actor and of each of the two critics
            alike (SB3's ``net_arch`` list; Table II: FC 256 -> 64).
        learning_rate: Adam learning rate of the actor, the critics and the entropy coefficient
            (Table II: 3e-4); > 0.  The curiosity networks have their own, ``curiosity.lr``.
        gamma: discount factor of the critics' TD target (Table II: 0.99); in (0, 1].
        tau: Polyak coefficient of the soft target-critic update, theta' <- (1 - tau) theta' + tau theta
            after every gradient step; in (0, 1].  SB3's default 0.005 (not in the paper).
        train_freq: env steps between two training updates; >= 1.  SB3's default 1 (not in the paper);
            the ``grad_every2`` arm sets 2.
        gradient_steps: gradient steps per training update; >= 1.  SB3's default 1 (not in the paper);
            the ``grad2`` arm sets 2.
        encoder: belief encoder that makes the state (``encoders.ENCODERS``): ``"gmm"``, the weighted
            GMM state of Eq. 14-15 (``encoders.GMMBeliefEncoder``: 26 inputs for L = 3); another
            encoder is not the paper's state.
        gmm_components: L, the number of GMM components fitted over theta = (x, y, q) (Sec. IV-A:
            3); >= 1.
        gmm_iters: EM iterations (at most this many M-steps) per decision, warm-started from the
            previous step's fit; >= 1.  5 is ours (not in the paper).
        curiosity: the curiosity module (``CuriosityConfig``: eta, eps and lr of Table II; Sec. IV-B,
            IV-D, Eq. 21); ``enabled=False`` is the "w/o curiosity" ablations' setting.
        reward: the pieces and constants of the extrinsic reward r_e (``RewardConfig``, Eq. 16-20).

    Study arms (defaults = what was trained so far; ``omit_at_default``: in manifests only when set):

        gmm_features: optional GMM state features (``encoders.GMMFeatures``: ``log_std``,
            ``relative``, ``prev_move``); all off is the state of Eq. 14-15.  Only with ``encoder="gmm"``.
        target_entropy: SAC's target entropy; None is SB3's ``"auto"``, -dim(A) = -1.  Why: -dim(A)
            is a rule of thumb for generic control, not given by the paper; for one heading it sets
            how noisy the policy's heading stays (a pre-squash std near 0.09, about 16 degrees, for a
            Gaussian at entropy -1), which decides how long it explores once the belief has settled.
        ent_coef_init: SAC's initial entropy coefficient (``ent_coef="auto_<init>"``; 1.0 is SB3's
            ``"auto"``).  Why: at 1 the entropy term is about the size of one step's extrinsic reward
            (around -1 to -2), so early training weighs exploration as much as the task until the
            tuned coefficient has come down.
        imitation_weight: w of the imitation arm (``cig_rl/imitation.py``: Infotaxis labels on the
            learner's states, an expert warm-up, an auxiliary actor loss w * mean|Q| * L_imit); 0 is
            off.  NOT the paper's method: a labelled variant that measures how far SAC is from what
            the state allows.
        ent_coef_max: a cap on SAC's tuned entropy coefficient alpha (``CuriositySAC``); 0 is none.  Why:
            under the imitation term the tuning raises alpha without bound (``sac._cap_ent_coef``).
        behaviour_cloning: the imitation arm's DAgger control: the same Infotaxis labels on the
            learner's own states, the actor trained on them alone, no critic
            (``imitation_sac.BehaviourCloningSAC``); needs ``imitation_weight`` > 0.
        info_obs: add each of 8 evenly spaced headings' expected information to the belief part of
            the state (``common/information_state.py``; the ``info_obs`` variant).
        env_rules: the training env's episode rules where they differ from the env preset's
            (``common/env_rules.py``): by default the "clip" boundary rule, which the checkpoint is
            also scored under (the protocol's one rule, docs/design.md section 4; Eq. 19's -5 is paid on
            each clipped move); a variant may set a convergence test and success radius of training.
            Always recorded; a manifest from before the protocol has none and rebuilds the suite's rule
            (its ``when_absent``, ``ste_bench/config_records.py``).
    """

    net_arch: tuple[int, ...] = (256, 64)
    learning_rate: float = 3e-4
    gamma: float = 0.99
    tau: float = 0.005            # SB3 default (not in the paper)
    train_freq: int = 1           # SB3 default (not in the paper)
    gradient_steps: int = 1       # SB3 default (not in the paper)
    encoder: str = "gmm"
    gmm_components: int = 3       # L = 3 (Sec. IV-A)
    gmm_iters: int = 5            # warm-started EM iterations per step
    curiosity: CuriosityConfig = field(default_factory=CuriosityConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    gmm_features: GMMFeatures = recorded_field(default_factory=GMMFeatures, omit_at_default=True)
    target_entropy: float | None = recorded_field(None, omit_at_default=True)
    ent_coef_init: float = recorded_field(1.0, omit_at_default=True)
    imitation_weight: float = recorded_field(0.0, omit_at_default=True)
    env_rules: EnvRules = recorded_field(default_factory=lambda: EnvRules(boundary="clip"), when_absent=EnvRules)
    ent_coef_max: float = recorded_field(0.0, omit_at_default=True)
    behaviour_cloning: bool = recorded_field(False, omit_at_default=True)
    info_obs: bool = recorded_field(False, omit_at_default=True)

    def __post_init__(self) -> None:
        check_learner_config(self)
        if not 0 < self.tau <= 1:
            raise ValueError(f"tau={self.tau} must lie in (0, 1]")
        if self.train_freq < 1 or self.gradient_steps < 1:
            raise ValueError(f"train_freq={self.train_freq} and gradient_steps={self.gradient_steps} must be >= 1")
        if self.gmm_components < 1 or self.gmm_iters < 1:
            raise ValueError(f"gmm_components={self.gmm_components} and gmm_iters={self.gmm_iters} must be >= 1")
        if self.encoder != "gmm" and self.gmm_features != GMMFeatures():
            raise ValueError(f"gmm_features={self.gmm_features} need encoder='gmm', not {self.encoder!r}")
        te = self.target_entropy
        if te is not None and (isinstance(te, bool) or not isinstance(te, int | float) or not math.isfinite(te)):
            raise ValueError(f"target_entropy={te!r} must be a finite number or None (SB3's -dim(A))")
        if not (isinstance(self.ent_coef_init, int | float) and self.ent_coef_init > 0
                and math.isfinite(self.ent_coef_init)):
            raise ValueError(f"ent_coef_init={self.ent_coef_init!r} must be a finite number > 0")
        if self.imitation_weight < 0:
            raise ValueError(f"imitation_weight={self.imitation_weight!r} must be >= 0 (0 is off)")
        if not (isinstance(self.ent_coef_max, int | float) and not isinstance(self.ent_coef_max, bool)
                and math.isfinite(self.ent_coef_max) and self.ent_coef_max >= 0):
            raise ValueError(f"ent_coef_max={self.ent_coef_max!r} must be a finite number >= 0 (0: no cap)")
        if not isinstance(self.behaviour_cloning, bool):
            raise ValueError(f"behaviour_cloning={self.behaviour_cloning!r} must be true or false")
        if self.behaviour_cloning and not self.imitation_weight > 0:
            raise ValueError("behaviour_cloning needs the Infotaxis labels of the imitation arm: set "
                             "imitation_weight > 0 (the dagger variant does)")

    def sb3_entropy_args(self) -> dict:
        """``ent_coef`` and ``target_entropy`` for SB3's SAC: ``"auto"`` / ``"auto"`` at the defaults
        (exactly what was passed before the options existed)."""
        ent_coef = "auto" if self.ent_coef_init == 1.0 else f"auto_{float(self.ent_coef_init)!r}"
        target = "auto" if self.target_entropy is None else float(self.target_entropy)
        return {"ent_coef": ent_coef, "target_entropy": target}


_ACTIVE_OFF = {"distance": False}  # "w/o active reward": I(p_{t+1}) alone
ETA_GRID = (0.5, 1.0, 2.5, 5.0, 10.0)  # the paper's sensitivity grid (Table V): eta_0.5 ... eta_10


#: The paper's variants: the default and the ablations of Table IV (the sensitivity grid of Table V is the
#: parametric ``eta_<x>``).
PAPER_VARIANTS: dict[str, dict] = {
    "default": {},
    "wo_curiosity_active": {"curiosity": {"enabled": False}, "reward": _ACTIVE_OFF},
    "wo_curiosity": {"curiosity": {"enabled": False}},
    "wo_active_reward": {"reward": _ACTIVE_OFF},
    "wo_pf_variance": {"reward": {"variance_adaptive": False}},
    "wo_decoupled": {"curiosity": {"decoupled": False}},
}

#: The study's arms (docs/cig_rl_study.md; module docstring): labelled variants, never the paper's rows.
STUDY_ARMS: dict[str, dict] = {
    "log_std": {"gmm_features": {"log_std": True}},
    "relative": {"gmm_features": {"relative": True}},
    "prev_move": {"gmm_features": {"prev_move": True}},  # not the paper's state
    "info_obs": {"info_obs": True},  # not the paper's state: each heading's expected information added
    "curiosity_fixed": {"curiosity": {"inverse_target": "cos_sin", "stop_gradient_target": True,
                                      "normalise_reward": True}},
    # ... and each of the three alone.
    "inverse_cos_sin": {"curiosity": {"inverse_target": "cos_sin"}},
    "stop_gradient_target": {"curiosity": {"stop_gradient_target": True}},
    "normalised_r_a": {"curiosity": {"normalise_reward": True}},
    "grad_every2": {"train_freq": 2, "gradient_steps": 1},
    "grad2": {"gradient_steps": 2},
    # The imitation arm's DAgger control (module docstring): the Infotaxis labels, behaviour cloning, no
    # critic; curiosity off (its networks would train for nothing).
    "dagger": {"imitation_weight": 1.0, "behaviour_cloning": True, "curiosity": {"enabled": False}},
}


class CIGRL(SB3Planner):
    """The CIG-RL planner: a trained SAC actor on the GMM belief state.

    Args:
        checkpoint: a training folder (or its model.zip) written by ``ste-bench train``; required to act.
        variant: training variant (used by ``learn``; a loaded checkpoint brings its own).
    """

    name = "cig_rl"
    config_class = CIGRLConfig
    VARIANTS = {**PAPER_VARIANTS, **STUDY_ARMS}
    PARAMETRIC_VARIANTS = {
        "eta": ("curiosity", "eta"),
        "reward_x<x>": ("reward", "scale"),
        "mi_x<x>": ("reward", "information_weight"),
        "ent_init<x>": ("ent_coef_init",),
        "target_ent": ("target_entropy",),
        "imitate<x>": ("imitation_weight",),
        "alpha_max<x>": ("ent_coef_max",),
    }
    model_path = "ste_bench.agents.cig_rl.sac:CuriositySAC"
    cfg: CIGRLConfig

    @property
    def model_class(self):
        """``sac.CuriositySAC`` (plain CIG-RL), or from ``imitation_sac.py`` ``BehaviourCloningSAC`` for the
        DAgger control (``behaviour_cloning``) and ``ImitationSAC`` for the imitation arm
        (``imitation_weight`` > 0)."""
        if self.cfg.behaviour_cloning or self.cfg.imitation_weight > 0:
            from . import imitation_sac

            return imitation_sac.BehaviourCloningSAC if self.cfg.behaviour_cloning else imitation_sac.ImitationSAC
        return super().model_class

    def checkpoint_objects(self) -> dict:
        # The curiosity config is rebuilt from the manifest's config, not unpickled from the model file.
        return {**super().checkpoint_objects(), "curiosity_cfg": self.cfg.curiosity}

    def build_model(self, vec_env, profile, seed: int):
        cfg = self.cfg
        imitation = {"imitation_weight": cfg.imitation_weight} if cfg.imitation_weight > 0 else {}
        return self.model_class(
            "MlpPolicy", vec_env, curiosity=cfg.curiosity, belief_dim=vec_env.observation_space.shape[0] - 2,
            learning_rate=cfg.learning_rate, buffer_size=profile.buffer_size, batch_size=profile.batch_size,
            learning_starts=profile.learning_starts, gamma=cfg.gamma, tau=cfg.tau, train_freq=cfg.train_freq,
            gradient_steps=cfg.gradient_steps, **cfg.sb3_entropy_args(), ent_coef_max=cfg.ent_coef_max,
            **imitation,
            policy_kwargs={"net_arch": list(cfg.net_arch)}, seed=seed, device="cpu", verbose=0,
        )

