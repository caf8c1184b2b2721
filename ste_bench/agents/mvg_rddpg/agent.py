"""MVG-RDDPG: recurrent DDPG on a multivariate-Gaussian (GMM) summary of the particle belief (Park,
Ladosz, Oh, IEEE RA-L 7(3):8323-8330, 2022), a baseline of the CIG-RL paper's Table III (env1: SR 90.6 %,
MTD 91.8; env2: 84.0 % / 98.4).

Method card.  The sources are Park's public code (GitHub mkpark2017/IROS_RDDPG-STE, its run's
``GMM3_Center_DDPG_GRU/model/2022_02_09_low_noise/.../env_n_net_parameters_train.txt``, and the env
GitHub mkpark2017/gym_ste_v2, ``gym_ste_v2/envs/pf_cent_gmm_conv/base.py`` over
``gym_ste_v2/envs/common/ste_pf_base.py``; read for facts, no code taken), which fix most details.
Per aspect: what Park's code does (**Public**), what this code does (**Ours**; ``park_env`` is the
variant with Park's episode rules), and **Why**.

* **State**
    - **Public** (``base.py``, ``_observation``; 28 values, min-max normalised): wind direction and
      speed (a sensor with +-5 deg, +-0.1 m/s), steps since the last new concentration maximum, the
      agent position, the last action, the last, the current and the highest reading (over
      ``conc_max`` = 100), 3 GMM components x (mean x, mean y, var x, var y, weight) of sklearn's
      ``GaussianMixture`` (20 iterations) on the particles' (x, y), refitted after a resampling (means
      weighted, variances unweighted over each hard-labelled cluster), and the filter's weighted mean
      and unweighted variance of x and y.
    - **Ours** (``MVGEncoder``, 28 values in [0, 1]): the same values, the agent position last (this
      package's encoder layout).  Where it differs: the GMM is the shared njit weighted EM
      (``belief/gmm.py`` through ``encoders.fit_belief_gmm(dims="xy")``: q fixed at 0, exactly a 2-D
      fit; cold start, 20 iterations) with the particle weights, its soft means / variances / weights
      ordered by weight, refitted when the particle set changed (a resampling moved it) and held in
      between; the filter's variance weighted; the wind the task's known V, chi (chi wrapped to
      [-pi, pi) over 2 pi, V over 20 m/s); readings over 100, clipped to [0, 1]; steps since the maximum counted
      over the readings so far including the current one (0 at a new maximum) over the step limit,
      the first reading counting (Park's env never compares it); last action 0 (0.5) at the start.
    - **Why**: Park's state wherever our simulator has the quantity; the weighted fit equals Park's
      unweighted one right after a resampling, where Park refits; our filter knows the wind (no wind
      sensor), and our readings can be negative (Gaussian noise, not truncated as in Park's env).
* **Actions**
    - **Public**: one value a in [-1, 1], heading a pi, a fixed step ``agent_v * delta_t`` = 4 m
      (``ste_pf_base.py``, ``_calculate_position``; 4 m/s x 1 s in the run's parameter file).
    - **Ours**: ``ContinuousHeading`` (heading a pi) at the suite's fixed 2 m step, also under
      ``park_env``.
    - **Why**: every planner of a table moves the same step, the CIG-RL paper's 2 m (Sec. V-A).
* **Reward**
    - **Public** (``base.py``, ``step``; ``ste_pf_base.py``, ``_step_reward``): +0.1 when a reading
      exceeds the highest so far, else 0; on convergence +100 when the particle mean is
      within eps = 8 m of the source, else 0, with no step reward in that step.  The border reward
      (``_border_reward``, -1) is commented out of that env's ``step``.
    - **Ours** (``MVGReward``): +0.1 for a reading above every earlier one of the episode and above 0
      (the highest so far starts at 0, as Park's); on convergence +100 within the training success
      radius (3 m, every learned agent's), else 0, with no step reward in that step; -1 for a refused
      move.  ``park_env``: no border reward, +100 within 8 m.
    - **Why**: Park's reward; the default pays -1 (the value of Park's ``_border_reward``, which his
      base env pays) because under the suite's rule a refused move would otherwise be free in training
      while the evaluation runner ends it as a failure.
    - **Audit** (docs/learned_planners.md, section 3): Park's reward pays ``head_to_estimate`` more on
      env1 (discounted -6.0 [-8.9, -3.4]) and does not separate them on env2: at gamma 0.95 its few
      short successes outweigh Infotaxis's sure, longer ones.  Park's own rules (``park_env``) tie on
      env1 and rank as intended on env2 (+5.9 [+2.7, +9.2]); the default keeps Park's published reward.
* **Goal test**
    - **Public** (``base.py``, ``step``): convergence when sqrt(var_x / Lx^2 + var_y / Ly^2 + var_q /
      max_q^2) < ``conv_eps`` = 0.05 (np.var of the particles, unweighted; Lx = Ly = 60 m, max_q = 5000),
      success when the particle mean is then within eps = 8 m (both as the run's parameter file records
      them; stored versions of ``ste_pf_base.py`` default to other values); an episode ends at
      convergence or at 300 steps only.
    - **Ours**: training, by default, the env's rule (sqrt(tr Cov(x, y)) < 0.1 m, +100 within 3 m);
      ``park_env``: ``normalised_std`` < 0.05 (the same form over the area and the q prior's width,
      5000, with the weighted variance) and +100 within 8 m.  Evaluation, under either: the runner's
      rule (``converged``, success within 1 m), the same for every row.
    - **Why**: the default is every learned agent's training rule; it is strict for this reward: at
      ``short`` only 4 (env1) and 2 (env2) of 501 training episodes reached the goal, so +100 was
      almost never seen.  ``park_env`` trains under Park's looser test (0.05 allows ~3 m of position
      spread on a 60 m area).
* **Boundary rule**
    - **Public** (``ste_pf_base.py``, ``_calculate_position``): the position clipped at the edge, the
      move counting, no penalty (the border reward commented out), the episode going on.  (The base
      env's own ``step`` pays -1 and ends the episode there; the GMM env overrides it.)
    - **Ours**: the protocol's one rule (``env_rules.boundary = "clip"``,
      ``common/env_rules.py``): the position clipped at the edge, the move counting, -1 in training
      (``MVGReward.out_of_area_penalty``, Park's ``_border_reward`` that his GMM env leaves out), in
      training and in evaluation (a checkpoint is scored under the rule it trained with).  ``park_env``
      (``PARK_ENV``) is Park's env: the same clip with no penalty, his goal test and his noise
      schedule.
    - **Why**: one rule for training and evaluation, Park's own; the -1 is Park's border reward, kept
      so that the default's reward is the one ``mvg_rddpg`` cites.
* **Exploration**
    - **Public** (IROS_RDDPG-STE ``GMM3_Center_DDPG_GRU/learning_rdpg.py`` and
      ``common/policy_networks.py``): a = mu(s | h) + sigma N(0, 1), wrapped back into [-1, 1] (a
      heading a pi is periodic), sigma linear from 1 to 0 over the first 10 % of training
      (``epsilon_rate`` 0.1 of max_episodes x 300 steps), on every step including the warm-up (no
      uniform-random warm-up).
    - **Ours** (the training protocol): the same noise, its std linear from 1 to a floor of 0.1 over the
      first 50,000 env steps (``exploration_steps``, ``exploration_final_std``; the same at every
      profile, a third of ``short``), 0.1 after; evaluation takes mu (deterministic).  ``park_env``
      keeps Park's schedule (to 0 over 10 % of the run: 15,000 env steps at ``short``, about the first 50
      episodes).
    - **Why**: Park's noise; a share of our much shorter budget ended exploration after ~50 episodes,
      and a std of 0 afterwards leaves a deterministic actor nothing to learn from but its own moves.
* **Learner** (``mvg_rddpg/recurrent.py``; SB3 has no recurrent DDPG, so the sequence replay buffer, the
  GRU actor and critic and the learner are ours, on SB3's ``OffPolicyAlgorithm`` / ``ReplayBuffer`` /
  ``BasePolicy`` and torch's ``nn.GRU``).  Park: actor FC 256 -> FC 64 -> GRU 32 -> tanh; critic the
  same on (state, action) concatenated at the input; critic lr 1e-4, actor lr 1e-5 (Adam), gamma 0.95,
  soft target update tau 1e-4 every gradient step, buffer 1e5, batch 128, one gradient step per env
  step, MSE critic loss, actor loss -Q; the replay stores each step with the actor's GRU state before
  and after it (``blength`` = 1: windows of one step) and both the actor and the critic start from that
  stored ACTOR state (the target networks from the state after the step).  We keep all of that
  (``seq_len`` = 1 by default; ``seq_<n>`` trains on windows of n steps that never cross an episode
  boundary, stored-state initialisation without burn-in: ours).  Park's GRU "dropout 0.2" acts only
  between stacked layers and there is one layer, so it is a no-op: left out.  The heads' initial
  weights U(-3e-3, 3e-3): Park's for the actor, DDPG's (Lillicrap et al.) for the critic (Park's
  critic initialiser is not public).  Ours, for the shared training loop: a step limit is not a
  terminal in the target (SB3's timeout handling; Park treats it as terminal); the warm-up is the
  profile's ``learning_starts`` (Park starts updating once the buffer is full, 1e5 steps); buffer and
  batch are Park's, capped by the profile's (``smoke`` keeps its small ones).
* **Training**: the shared loop (TRAIN-branch scenarios, the env's rules above).

* **Information state** (the labelled variant ``info_obs``; not the method's state)
    - **What it changes**: the state above plus, for each of 8 evenly spaced headings (its action is any
      heading), the expected information of the next reading there divided by the largest, I(p_k) / I_max
      (Infotaxis's kernels and reading grid, ``common/information_state.py``; 0 for a move that leaves the
      area), and I_max / log 50: 9 more inputs (28 -> 37), before the GRU.  Reward, learner, exploration
      and episode rules are unchanged, so the reward audit stands.
    - **Why**: the same for every agent, stated once in ``common/information_state.py``.

Variants: ``default``; ``info_obs`` (the information state above); ``wo_gru`` (the GRU replaced by a dense
layer of the same width: Park's "without GRU" ablation, 86.2 % vs 92.2 % in his runs); ``park_env``
(Park's episode rules: clip, no border reward, convergence at normalised std 0.05, success within 8 m);
``seq_<n>`` (windows of n steps); composable with ``+``.

Version history:

* Before the training protocol (``docs/learned_planners.md``, section 1; checkpoints whose manifest has
  no ``env_rules``): the refusal at the boundary (the agent stays, senses again, gets -1; scored under
  ``out_of_area``) and Park's noise schedule (to 0 over 10 % of the run).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ...belief.view import BeliefView
from ...config_records import recorded_field
from ...planner import Observation, Task
from ..common.encoders import BeliefEncoder, fit_belief_gmm
from ..common.env_rules import EnvRules
from ..common.rewards import RewardConfig
from ..common.sb3_planner import SB3Planner

if TYPE_CHECKING:
    from ...envs import EnvSpec


@dataclass(frozen=True)
class MVGReward:
    """Park's reward (module docstring), with our out-of-area rule.

    Attributes:
        new_max_bonus: reward of a step whose reading exceeds every earlier reading of the episode (0.1).
        success_bonus: reward on convergence with the estimate within the training radius (100; 0 otherwise).
        out_of_area_penalty: reward of a refused move out of the area (-1, Park's base env's border reward).
    """

    new_max_bonus: float = 0.1
    success_bonus: float = 100.0
    out_of_area_penalty: float = -1.0


@dataclass(frozen=True)
class MVGRDDPGConfig:
    """Hyperparameters of MVG-RDDPG (Park's public code unless the module docstring says "ours").

    Attributes:
        net_arch: FC widths before the GRU, actor and critic alike (256, 64).
        gru_hidden: GRU width H (32).
        recurrent: False replaces the GRU by a dense layer of width H (the ``wo_gru`` ablation).
        learning_rate: the critic's Adam learning rate (1e-4).
        actor_learning_rate: the actor's (1e-5).
        gamma: discount (0.95).
        tau: soft target update per gradient step (1e-4).
        buffer_size, batch_size: replay capacity and minibatch (1e5, 128), each capped by the profile's.
        train_freq, gradient_steps: one gradient step per env step.
        seq_len: steps per sampled window (1: Park's ``blength``).
        exploration_fraction: share of the training steps over which the noise std decays to 0 (0.1);
            used only when ``exploration_steps`` is 0 (the checkpoints trained before the training protocol).
        exploration_initial_std: noise std at the start, in units of a (1.0: Park's noise level 1).
        exploration_steps: env steps over which the std decays to its floor (50,000, the same at every
            profile, as the DQN agents' epsilon); 0 = ``exploration_fraction`` of the run.
        exploration_final_std: the std's floor after the decay (0.1 in units of a: a heading std of
            18 degrees; the 0.05 of the DQN agents' epsilon in kind), so the agent keeps exploring.
        final_layer_init: the output layers' U(-x, x) initialisation (3e-3).
        encoder: ``"mvg"``, the 28-value state of ``MVGEncoder`` (the only one).
        gmm_components: GMM components over particle (x, y) (3).
        gmm_iters: EM iterations per refit (20, cold start).
        conc_max: reading normalisation, readings / conc_max clipped at 1 (100).
        wind_speed_max: wind speed normalisation, V / wind_speed_max (20 m/s).
        reward: ``MVGReward``.
        env_rules: the training env's episode rules where they differ from the env preset's
            (``common/env_rules.py``): by default the "clip" boundary rule, which the checkpoint is
            also scored under (the protocol's one rule); the ``park_env`` variant sets Park's.
        info_obs: add each of 8 evenly spaced headings' expected information to the state
            (``common/information_state.py``; the ``info_obs`` variant).

    A manifest written before the training protocol (no ``env_rules``, no ``exploration_steps``) rebuilds
    the config it was trained with (the fields' ``when_absent``, ``ste_bench/config_records.py``).
    """

    net_arch: tuple[int, ...] = (256, 64)
    gru_hidden: int = 32
    recurrent: bool = True
    learning_rate: float = 1e-4
    actor_learning_rate: float = 1e-5
    gamma: float = 0.95
    tau: float = 1e-4
    buffer_size: int = 100_000
    batch_size: int = 128
    train_freq: int = 1
    gradient_steps: int = 1
    seq_len: int = 1
    exploration_fraction: float = 0.1
    exploration_initial_std: float = 1.0
    final_layer_init: float = 3e-3
    encoder: str = "mvg"
    gmm_components: int = 3
    gmm_iters: int = 20
    conc_max: float = 100.0
    wind_speed_max: float = 20.0
    reward: MVGReward = field(default_factory=MVGReward)
    env_rules: EnvRules = recorded_field(default_factory=lambda: EnvRules(boundary="clip"), when_absent=EnvRules)
    exploration_steps: int = recorded_field(50_000, when_absent=0)
    exploration_final_std: float = recorded_field(0.1, when_absent=0.0)
    info_obs: bool = recorded_field(False, omit_at_default=True)

    def __post_init__(self) -> None:
        if not (self.net_arch and all(isinstance(n, int) and not isinstance(n, bool) and n >= 1
                                      for n in self.net_arch)):
            raise ValueError(f"net_arch={self.net_arch!r} must be one or more layer widths >= 1")
        for name in ("gru_hidden", "buffer_size", "batch_size", "train_freq", "gradient_steps", "seq_len",
                     "gmm_components", "gmm_iters"):
            value = getattr(self, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                raise ValueError(f"{name}={value!r} must be an integer >= 1")
        for name in ("learning_rate", "actor_learning_rate", "conc_max", "wind_speed_max", "final_layer_init"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}={value!r} must be a finite number > 0")
        if not 0 < self.gamma <= 1:
            raise ValueError(f"gamma={self.gamma} must lie in (0, 1]")
        if not 0 < self.tau <= 1:
            raise ValueError(f"tau={self.tau} must lie in (0, 1]")
        if not 0 < self.exploration_fraction <= 1:
            raise ValueError(f"exploration_fraction={self.exploration_fraction} must lie in (0, 1]")
        if not (math.isfinite(self.exploration_initial_std) and self.exploration_initial_std >= 0):
            raise ValueError(f"exploration_initial_std={self.exploration_initial_std} must be a finite number >= 0")
        if isinstance(self.exploration_steps, bool) or not (isinstance(self.exploration_steps, int)
                                                            and self.exploration_steps >= 0):
            raise ValueError(f"exploration_steps={self.exploration_steps!r} must be an integer >= 0 "
                             "(0: exploration_fraction of the run)")
        if not (math.isfinite(self.exploration_final_std)
                and 0 <= self.exploration_final_std <= self.exploration_initial_std):
            raise ValueError(f"exploration_final_std={self.exploration_final_std} must lie in "
                             f"[0, exploration_initial_std={self.exploration_initial_std}]")
        if self.encoder != "mvg":
            raise ValueError(f"encoder={self.encoder!r}: MVG-RDDPG has one state, 'mvg'")
        if not self.recurrent and self.seq_len != 1:
            raise ValueError(f"seq_len={self.seq_len} needs the GRU (recurrent=True): without it windows are "
                             "single steps")


# ---------------------------------------------------------------------------------------------- state
def _wrap_angle(a: float) -> float:
    """a (rad) wrapped into [-pi, pi)."""
    return (float(a) + math.pi) % (2.0 * math.pi) - math.pi


class MVGEncoder(BeliefEncoder):
    """MVG-RDDPG's 28-value state (module docstring), every value in [0, 1].

    Layout (belief part, 26 values, then the position, 2):

    ======  ======================================================================================
    0       wind direction: (wrap(chi) / pi + 1) / 2, chi the task's wind angle (rad)
    1       wind speed: V / ``wind_speed_max``
    2       steps since the highest reading so far was taken (0: the current one) / max_steps
    3       last action: (a + 1) / 2, a = wrap(last heading) / pi (0.5 at the start)
    4, 5    the previous reading (0 at the start) and the current one, / ``conc_max``
    6       the highest reading before the current one (0 at the start) / ``conc_max``
    7-21    per GMM component l (weight descending): mean x, mean y (over the area), var x, var y
            (over the area squared), weight
    22-25   the filter's weighted mean x, mean y (over the area), var x, var y (over the area squared)
    26, 27  the agent position (over the area)
    ======  ======================================================================================

    The readings are not part of the belief: the caller sets ``readings`` (the episode's readings so
    far, (T,), the current one last) before each ``encode``, which consumes them (the training env from
    its filter, the planner from ``Observation.readings``).  ``reset`` keeps them (the env senses before
    it resets its encoder).  The GMM is refitted when the particles' (x, y) differ from those of the last
    fit (a resampling moved them) and at the first ``encode`` of an episode; its 15 features are held
    in between.

    Args:
        n_components: GMM components (3); n_iter: EM iterations per refit (20).
        conc_max: reading scale (100); wind_speed_max: wind speed scale (20 m/s).
    """

    name = "mvg"
    #: Values per GMM component: mean x, mean y, var x, var y, weight.
    PER_COMPONENT = 5

    def __init__(self, n_components: int = 3, n_iter: int = 20, conc_max: float = 100.0,
                 wind_speed_max: float = 20.0):
        self.n_components = int(n_components)
        self.n_iter = int(n_iter)
        self.conc_max = float(conc_max)
        self.wind_speed_max = float(wind_speed_max)
        self.belief_dim = 7 + self.PER_COMPONENT * self.n_components + 4
        self.readings: np.ndarray | None = None
        self._fit_xy: tuple[np.ndarray, np.ndarray] | None = None
        self._gmm = np.zeros(self.PER_COMPONENT * self.n_components)

    def reset(self, task: Task) -> None:
        super().reset(task)
        self._fit_xy = None
        self._gmm = np.zeros(self.PER_COMPONENT * self.n_components)

    def _gmm_features(self, belief: BeliefView) -> np.ndarray:
        x, y = np.asarray(belief.x), np.asarray(belief.y)
        last = self._fit_xy
        if last is None or not (np.array_equal(last[0], x) and np.array_equal(last[1], y)):
            fit = fit_belief_gmm(belief, self.n_components, self._scales, self._offsets, dims="xy", init=None,
                                 n_iter=self.n_iter)
            var = fit.variances
            self._gmm = np.column_stack([fit.means[:, 0], fit.means[:, 1], var[:, 0], var[:, 1],
                                         fit.weights]).ravel()
            self._fit_xy = (x.copy(), y.copy())
        return self._gmm

    def belief_part(self, belief: BeliefView) -> np.ndarray:
        """(26,) the belief part; needs ``readings`` (see the class docstring), which it consumes."""
        z = self.readings
        if z is None or len(z) == 0:
            raise RuntimeError("MVGEncoder needs the episode's readings: set encoder.readings before encode()")
        self.readings = None
        z = np.asarray(z, dtype=np.float64)
        t = z.shape[0] - 1
        top = float(z.max())
        since = t - int(np.argmax(z)) if top > 0 else t  # the first occurrence of the maximum set the record
        plume = self.task.plume
        head = np.array([
            (_wrap_angle(plume.chi) / math.pi + 1.0) / 2.0,
            plume.V / self.wind_speed_max,
            since / self.task.max_steps,
            (self._last_action + 1.0) / 2.0,
            (z[-2] if t >= 1 else 0.0) / self.conc_max,
            z[-1] / self.conc_max,
            (float(z[:-1].max()) if t >= 1 else 0.0) / self.conc_max,
        ])
        mean = (np.asarray(belief.mean[:2]) - self._offsets[:2]) / self._scales[:2]
        var = np.diag(belief.cov)[:2] / self._scales[:2] ** 2
        return np.concatenate([head, self._gmm_features(belief), mean, var])

    def encode(self, belief: BeliefView, position, last_heading: float | None = None) -> np.ndarray:
        """(28,) float32 observation; ``last_heading`` (rad) is the heading of the move just taken."""
        self._last_action = 0.0 if last_heading is None else _wrap_angle(last_heading) / math.pi
        return super().encode(belief, position)


# ----------------------------------------------------------------------------------------- training env
def _make_env_class():
    """``MVGEnv`` (defined on first use, so this module imports without gymnasium)."""
    from ..common.env import STEEnv

    class MVGEnv(STEEnv):
        """The shared training env with Park's reward (``MVGReward``) and the readings fed to ``MVGEncoder``.

        The base env runs with no information or distance term (so no mutual information is computed)
        and refuses moves out of the area; ``step`` replaces its reward by Park's (module docstring).
        """

        def __init__(self, env: EnvSpec, encoder: MVGEncoder, reward: MVGReward, seed: int = 0, actions=None):
            base = RewardConfig(information=False, distance=False, out_of_area_ends_episode=False)
            super().__init__(env, encoder, base, seed, actions=actions)
            self.mvg_reward = reward

        def _on_reading(self) -> None:
            self.encoder.readings = self.pf.readings  # what the next encode consumes

        def step(self, action):
            obs, _, terminated, truncated, info = super().step(action)
            cfg, z = self.mvg_reward, self.pf.readings
            terms = {}
            if info["reason"] == "converged":
                reward = cfg.success_bonus if info["is_success"] else 0.0
                terms["goal"] = reward
            else:
                border = info["refused_move"] or info["clipped_move"]  # refused (suite rule) or clipped
                reward = cfg.out_of_area_penalty if border else 0.0
                if border:
                    terms["boundary"] = cfg.out_of_area_penalty
                if z[-1] > max(float(z[:-1].max()), 0.0):  # the highest so far starts at 0 (Park's)
                    reward += cfg.new_max_bonus
                    terms["new_max"] = cfg.new_max_bonus
            info["reward_terms"] = terms  # Park's pieces replace the env's
            return obs, float(reward), terminated, truncated, info

    return MVGEnv


#: The ``park_env`` variant: the training rules of Park's MVG-RDDPG env (gym_ste_v2
#: ``envs/pf_cent_gmm_conv/base.py`` over ``envs/common/ste_pf_base.py``), each in place of ours:
#: the position clipped at the border and the move counting, with no border reward (``_border_reward``
#: is commented out of that env's ``step``); an episode ends at convergence or the step limit only; the
#: goal test sqrt(var x / Lx^2 + var y / Ly^2 + var q / q_max^2) < 0.05 (our ``normalised_std``, the same
#: form over the env's area and q prior) and +100 only when the estimate then lies within 8 m
#: (``eps = 8.0``).  Evaluation scores it under the same clip rule and the suite's own stop rule.
PARK_ENV = {"env_rules": {"boundary": "clip", "convergence_metric": "normalised_std", "convergence_threshold": 0.05,
                          "train_success_radius": 8.0},
            "reward": {"out_of_area_penalty": 0.0},
            # Park's noise schedule: a share of the run (epsilon_rate 0.1 of max_episodes x 300 steps), to 0.
            "exploration_steps": 0, "exploration_final_std": 0.0}


# --------------------------------------------------------------------------------------------- planner
class MVGRDDPG(SB3Planner):
    """The MVG-RDDPG planner: a trained GRU actor's heading on the 28-value state, its hidden state
    carried across the steps of an episode and reset at each new one.

    Args:
        checkpoint: a training folder (or its model.zip) written by ``ste-bench train``; required to act.
        variant: training variant (used by ``learn``; a loaded checkpoint brings its own).
        feasible: the evaluation option of every ``SB3Planner``; ``action`` must stay deterministic
            (DDPG has no action distribution: ``stochastic`` is refused on loading).
    """

    name = "mvg_rddpg"
    config_class = MVGRDDPGConfig
    VARIANTS = {"default": {}, "wo_gru": {"recurrent": False}, "park_env": PARK_ENV,
                "info_obs": {"info_obs": True}}  # info_obs: not Park's state (method card)
    PARAMETRIC_VARIANTS = {"seq": ("seq_len",)}
    model_path = "ste_bench.agents.mvg_rddpg.recurrent:RecurrentDDPG"
    cfg: MVGRDDPGConfig

    def make_encoder(self) -> MVGEncoder:
        cfg = self.cfg
        return MVGEncoder(cfg.gmm_components, cfg.gmm_iters, cfg.conc_max, cfg.wind_speed_max)

    def make_env(self, env_spec: EnvSpec, seed: int):
        return _make_env_class()(env_spec, self.state_encoder(), self.cfg.reward, seed, actions=self.actions())

    def build_model(self, vec_env, profile, seed: int):
        cfg = self.cfg
        buffer_size = min(cfg.buffer_size, profile.buffer_size)
        if buffer_size <= profile.max_steps:
            raise ValueError(f"replay buffer of {buffer_size} steps must hold more than one episode "
                             f"({profile.max_steps} steps)")
        return self.model_class(
            "GRUPolicy", vec_env, learning_rate=cfg.learning_rate, actor_learning_rate=cfg.actor_learning_rate,
            buffer_size=buffer_size, learning_starts=profile.learning_starts,
            batch_size=min(cfg.batch_size, profile.batch_size), tau=cfg.tau, gamma=cfg.gamma,
            train_freq=cfg.train_freq, gradient_steps=cfg.gradient_steps, seq_len=cfg.seq_len,
            exploration_fraction=cfg.exploration_fraction, exploration_initial_std=cfg.exploration_initial_std,
            exploration_steps=cfg.exploration_steps, exploration_final_std=cfg.exploration_final_std,
            policy_kwargs={"net_arch": list(cfg.net_arch), "gru_hidden": cfg.gru_hidden, "recurrent": cfg.recurrent,
                           "final_layer_init": cfg.final_layer_init},
            seed=seed, device="cpu", verbose=0,
        )

    # ---- evaluation: the hidden state ----------------------------------------------------------------
    def reset(self, task: Task, rng: np.random.Generator) -> None:
        super().reset(task, rng)
        self._hidden = None  # h = 0 at the first step of every episode

    def act(self, obs: Observation) -> float:
        self.encoder.readings = obs.readings
        return super().act(obs)

    def policy_action(self, state: np.ndarray) -> np.ndarray:
        """The actor's action mu(s_t | h_t) for one observation; h_{t+1} is kept for the next step."""
        import torch as th

        with th.no_grad():
            action, self._hidden = self.policy.actor.step(th.as_tensor(state).unsqueeze(0), self._hidden)
        return action.cpu().numpy()[0]

    def __deepcopy__(self, memo):
        new = super().__deepcopy__(memo)
        new._hidden = None  # a copy starts its own episodes (reset sets it again)
        return new


__all__ = ["MVGEncoder", "MVGRDDPG", "MVGRDDPGConfig", "MVGReward"]
