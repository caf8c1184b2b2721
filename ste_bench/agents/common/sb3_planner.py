"""The base of learned planners on stable-baselines3: everything about an agent that is not its method.

How to add an agent, with a complete one: ``agents/README.md`` ("Adding a learned planner").

What the base does, once for every agent:

* **Variants** (``variant_config``): ``VARIANTS[name]`` is a nested dict of overrides of the config's
  defaults (``{"curiosity": {"enabled": False}}``); ``PARAMETRIC_VARIANTS`` maps a prefix to a field path
  for variants that carry a number (CIG-RL's ``eta_<x>`` is ``{"eta": ("curiosity", "eta")}``; a key
  ending in ``<x>`` is the whole name, ``{"reward_x<x>": ("reward", "scale")}`` reads ``reward_x0.1``).
  ``a+b`` composes variants: the overrides of each part in order, deep-merged (a later part wins
  where two set the same field); the composed name is the folder and results label as it stands
  (``names.check_name`` accepts ``+``).  Every
  config is checked (``configs.check_config`` and the dataclasses' own ``__post_init__``) before
  anything is built, so an unknown variant or a value like ``eta_nan`` is one ValueError that names the
  variant and lists the choices, and no training folder is made.
* **Training** (``training.Trainer``, the protocol that ``training.train`` calls): ``name``, ``variant``,
  ``config_dict()``, ``make_env(env_spec, seed)`` (``STEEnv`` with the config's encoder, reward and
  action set), ``build_model`` (the agent's) and ``model_class``; ``learn`` runs it under a profile.
* **Evaluation**: ``checkpoint=`` loads a training folder (or its model.zip): the manifest must belong
  to this agent and match the model's sha256, the config comes from the manifest, the model's input
  size must be the encoder's; one-line ``CheckpointError`` otherwise.  Torch runs on one thread (the
  runner parallelises across episodes).  ``act`` encodes the observation with a fresh encoder of the
  config (the one training used), asks ``policy_action`` for the deterministic action and returns
  ``heading_of(action)``.
* **Evaluation options** (``--config KEY=VALUE``; they change how a loaded policy is used, never the
  training config): ``action`` = ``"deterministic"`` (default: the policy's mode) or ``"stochastic"``
  (``sample_action``: a draw from the actor's squashed Gaussian, tanh(mean + std * noise), the noise
  from a ``torch.Generator`` seeded in ``reset`` from the episode's planner rng, so an episode depends
  only on its scenario, never on the worker) or ``"circular_mean"`` (``circular_mean_action``: the
  circular mean of the heading pi a under that distribution, deterministic; for ``ContinuousHeading``,
  whose a = -1 and a = +1 are one heading, so the mode tanh(mean) can point opposite to where the
  distribution's mass is); ``feasible`` = ``False`` (default) or ``True``
  (a heading whose move would leave the area becomes the nearest feasible one,
  ``actions.nearest_feasible_heading``).  ``config()`` records an option only when it is not at its
  default (``EvalOptions``), so results made before the options existed stay bound to their config.
* ``config()`` (for results manifests), ``save`` / ``load``, and a ``__deepcopy__`` that shares the
  read-only policy (the runner deep-copies a planner for its warm-up).

What an agent declares: ``config_class`` (with an ``encoder`` field, and any of
``BASE_CONFIG_FIELDS``, which the base reads through ``base_setting``: a field the config lacks takes
that table's default) and a model class; an agent's own SB3 model class derives from
``learner_model.LearnerModel`` to declare the classes its checkpoints name and its training-log columns.

Hooks an agent may override: ``make_encoder`` (default: ``make_encoder(cfg.encoder)``, with
``gmm_components`` / ``gmm_iters`` / ``gmm_features`` for ``gmm``; the observation is
``state_encoder``'s: that encoder, with each heading's expected information added when the config's
``info_obs`` is set, ``information_state.py``), ``information_headings``, ``actions``,
``reward_config`` (default: ``cfg.reward``), ``make_env``, ``policy_action`` (e.g. a recurrent policy
carrying its hidden state across steps; reset it in ``reset``) and ``heading_of``.
"""

from __future__ import annotations

import abc
import importlib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ...planner import LearnedPlanner, Observation, Task
from . import encoders
from .actions import ContinuousHeading, HeadingActions, circular_mean_heading_action, nearest_feasible_heading
from .checkpoint import (
    LOG_NAME,
    MANIFEST_NAME,
    MODEL_NAME,
    SNAPSHOTS_KEY,
    CheckpointError,
    resolve_checkpoint,
    snapshot_path,
    snapshot_steps_of,
    verified_manifest,
)
from .configs import (
    apply_overrides,
    check_config,
    config_from_dict,
    config_to_dict,
    merge_overrides,
    parse_number,
    recorded_field,
)
from .learner_model import declared_by
from .rewards import RewardConfig

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.policies import BasePolicy
    from stable_baselines3.common.vec_env import VecEnv

    from ...envs import EnvSpec
    from .env import STEEnv
    from .profiles import TrainingProfile


@dataclass(frozen=True)
class EvalOptions:
    """How a loaded policy is used at evaluation (``--config KEY=VALUE``; never the training config),
    recorded in a run's config only when not at the default, so results folders made before the
    options existed stay bound to the same config (``config_records``).

    Attributes:
        action: "deterministic" (the policy's mode), "stochastic" or "circular_mean" (module docstring).
        feasible: turn a heading that would leave the area into the nearest feasible one.
    """

    action: str = recorded_field("deterministic", omit_at_default=True)
    feasible: bool = recorded_field(False, omit_at_default=True)


class SB3Planner(LearnedPlanner):
    """A learned planner whose policy is a stable-baselines3 model (see the module docstring).

    Args:
        checkpoint: a training folder (or its model.zip) written by ``ste-bench train``; required to act.
        variant: training variant (used by ``learn``; a loaded checkpoint brings its own).
        action: evaluation option, ``"deterministic"`` (the policy's mode), ``"stochastic"`` (a draw
            from a SAC-style actor's distribution, seeded per episode) or ``"circular_mean"`` (that
            distribution's circular-mean heading; ``ContinuousHeading`` only); see the module docstring.
        feasible: evaluation option; True turns a heading that would leave the area into the nearest
            feasible heading (``actions.nearest_feasible_heading``).

    Attributes:
        cfg: the config (an instance of ``config_class``).
        policy: the loaded SB3 policy (None until a checkpoint is loaded).
        manifest, checkpoint: the loaded checkpoint's manifest and folder (None without one).
    """

    #: The config dataclass (frozen; its field defaults are the ``default`` variant).  Besides the
    #: agent's own fields it may carry those of ``BASE_CONFIG_FIELDS``; it must carry ``encoder``.
    config_class: ClassVar[type]
    #: The config fields this base reads, with the value it takes when ``config_class`` has no such
    #: field (``base_setting``); ``encoder`` (a name of ``encoders.make_encoder``) has none: it is
    #: required, checked where the agent class is defined.
    BASE_CONFIG_FIELDS: ClassVar[dict[str, Any]] = {
        "encoder": None,
        "reward": None,          # the training reward (``RewardConfig``); None: ``RewardConfig()``
        "env_rules": None,       # ``env_rules.EnvRules`` applied to the training env; None: the env as is
        "info_obs": False,       # each heading's expected information in the state (``information_state``)
        "train_freq": None,      # SB3's ``train_freq``; None: the model class's default
        "gmm_components": None,  # the ``gmm`` encoder's options; None: the encoder's defaults
        "gmm_iters": None,
        "gmm_features": None,
    }
    REQUIRED_CONFIG_FIELDS: ClassVar[tuple[str, ...]] = ("encoder",)
    #: Named variants: nested overrides of the config's defaults.
    VARIANTS: ClassVar[dict[str, dict]] = {"default": {}}
    #: Variants carrying a number: prefix -> path of the field it sets (``<prefix>_<x>``); a key that
    #: ends in ``<x>`` is the name's template itself (``"reward_x<x>"``: ``reward_x0.1``).
    PARAMETRIC_VARIANTS: ClassVar[dict[str, tuple[str, ...]]] = {}
    #: Joins variants into one (``wo_curiosity+eta_2.5``): each part's overrides in order, deep-merged.
    VARIANT_SEPARATOR: ClassVar[str] = "+"
    #: "package.module:Class" of the SB3 algorithm (imported on first use, so the module needs no torch).
    model_path: ClassVar[str]
    ACTION_CHOICES: ClassVar[tuple[str, ...]] = ("deterministic", "stochastic", "circular_mean")
    #: The name ``build_model`` gives SB3 for the policy (``model_class.policy_aliases``): its class is
    #: what loading a checkpoint uses (unless the model class's ``checkpoint_classes`` names one).
    policy_alias: ClassVar[str] = "MlpPolicy"
    #: Saved entries SB3 rebuilds when it loads a model or at the next ``learn`` (schedules, the last
    #: observation, episode statistics): loading passes None for them instead of unpickling them.
    REBUILT_ON_LOAD: ClassVar[tuple[str, ...]] = ("lr_schedule", "exploration_schedule", "_last_obs",
                                                  "_last_original_obs", "_last_episode_starts", "ep_info_buffer",
                                                  "ep_success_buffer")

    #: The field names of ``config_class`` (set where the agent class is defined).
    _config_fields: ClassVar[frozenset[str]] = frozenset()

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if "config_class" not in cls.__dict__:
            return  # an intermediate base (``DQNPlanner``): its agents declare the class
        names = frozenset(f.name for f in fields(cls.config_class))
        missing = [name for name in cls.REQUIRED_CONFIG_FIELDS if name not in names]
        if missing:
            raise TypeError(f"agent {cls.__module__}:{cls.__qualname__}: config_class "
                            f"{cls.config_class.__name__} has no field {', '.join(missing)}; add it (e.g. "
                            "encoder: str = \"mean_std\", a name of ste_bench.agents.common.encoders)")
        cls._config_fields = names

    def base_setting(self, name: str) -> Any:
        """The config's value of ``BASE_CONFIG_FIELDS[name]``, or that entry's default when the agent's
        ``config_class`` has no such field."""
        return getattr(self.cfg, name) if name in self._config_fields else self.BASE_CONFIG_FIELDS[name]

    def __init__(self, checkpoint: str | Path | None = None, variant: str = "default",
                 action: str = "deterministic", feasible: bool = False):
        if action not in self.ACTION_CHOICES:
            raise ValueError(f"action={action!r}: choose one of {', '.join(self.ACTION_CHOICES)}")
        if not isinstance(feasible, (bool, np.bool_)):
            raise ValueError(f"feasible={feasible!r}: choose one of true, false")
        self.action, self.feasible = action, bool(feasible)
        self._last_heading: float | None = None  # the heading act() returned last (None: none yet)
        self.variant = variant
        self.cfg = self.variant_config(variant)
        self.checkpoint: str | None = None
        self.snapshot: int | None = None  # S when the model is the folder's snapshot at S env steps
        self.manifest: dict | None = None
        self.policy: BasePolicy | None = None
        self._sampler = None  # the episode's torch.Generator (action="stochastic"; made in reset)
        if checkpoint is not None:
            self._load_checkpoint(checkpoint)

    # ---- variants -----------------------------------------------------------------------------
    @staticmethod
    def _parametric_start(key: str) -> str:
        """What a parametric variant's name starts with: ``eta`` -> ``eta_``, ``reward_x<x>`` -> ``reward_x``."""
        return key[: -len("<x>")] if key.endswith("<x>") else key + "_"

    @classmethod
    def variant_choices(cls) -> list[str]:
        """Every variant name, parametric ones as ``<prefix>_<x>`` (or their ``...<x>`` template)."""
        return [*cls.VARIANTS, *(cls._parametric_start(key) + "<x>" for key in cls.PARAMETRIC_VARIANTS)]

    @classmethod
    def variant_overrides(cls, variant: str) -> dict | None:
        """The nested overrides of ``variant``; None when it is not a variant of this agent.  A composed
        variant (``a+b``, ``VARIANT_SEPARATOR``) merges its parts' overrides in order.

        Raises:
            ValueError: a parametric variant whose number does not parse, or a composed variant with a
                part that is not a variant.
        """
        parts = variant.split(cls.VARIANT_SEPARATOR)
        if len(parts) == 1:
            return cls._single_overrides(variant)
        merged: dict = {}
        for part in parts:
            overrides = cls._single_overrides(part)
            if overrides is None:
                raise ValueError(f"unknown part {part!r} (variants join with {cls.VARIANT_SEPARATOR!r})")
            merged = merge_overrides(merged, overrides)
        return merged

    @classmethod
    def _single_overrides(cls, variant: str) -> dict | None:
        """The overrides of one named or parametric variant; None when it is neither."""
        if variant in cls.VARIANTS:
            return cls.VARIANTS[variant]
        # The longest start first, so one prefix that begins another never shadows it.
        for key, path in sorted(cls.PARAMETRIC_VARIANTS.items(), key=lambda kv: -len(cls._parametric_start(kv[0]))):
            start = cls._parametric_start(key)
            if variant.startswith(start):
                default: Any = cls.config_class()
                for name in path:
                    default = getattr(default, name)
                try:
                    value = parse_number(variant[len(start):], default)
                except ValueError:
                    raise ValueError(f"{start}<x> needs a number, e.g. {start}2.5") from None
                overrides: dict = {path[-1]: value}
                for name in reversed(path[:-1]):
                    overrides = {name: overrides}
                return overrides
        return None

    @classmethod
    def variant_config(cls, variant: str) -> Any:
        """The checked config of ``variant``.

        Raises:
            ValueError: one line naming the variant and listing the choices (unknown variant, a number
                that does not parse, or a value the config refuses, e.g. ``eta_nan``).
        """
        choices = ", ".join(cls.variant_choices())
        try:
            overrides = cls.variant_overrides(variant)
        except ValueError as err:
            raise ValueError(f"{cls.name} variant {variant!r}: {err}; choose one of {choices}") from None
        if overrides is None:
            raise ValueError(f"unknown {cls.name} variant {variant!r}: choose one of {choices}")
        try:
            cfg = apply_overrides(cls.config_class(), overrides)
            check_config(cfg)
        except (TypeError, ValueError) as err:
            raise ValueError(f"{cls.name} variant {variant!r}: {err}; choose one of {choices}") from None
        return cfg

    # ---- the pieces shared by training and evaluation ----------------------------------------
    def make_encoder(self) -> encoders.BeliefEncoder:
        """A fresh encoder of the config: the same one in training (``make_env``) and evaluation (``act``).
        For ``gmm``, the config's ``gmm_components`` / ``gmm_iters`` / ``gmm_features`` where it has them
        (``base_setting``)."""
        kwargs = {}
        if self.cfg.encoder == "gmm":
            for field, arg in (("gmm_components", "n_components"), ("gmm_iters", "n_iter"),
                               ("gmm_features", "features")):
                value = self.base_setting(field)
                if value is not None:
                    kwargs[arg] = value
        return encoders.make_encoder(self.cfg.encoder, **kwargs)

    def state_encoder(self) -> encoders.BeliefEncoder:
        """The encoder of the policy's observation, in training and evaluation: ``make_encoder``'s,
        wrapped in the information state (``information_state.InformationState`` over
        ``information_headings``) when the config's ``info_obs`` is set."""
        encoder = self.make_encoder()
        if self.base_setting("info_obs"):
            from .information_state import InformationState

            encoder = InformationState(encoder, self.information_headings())
        return encoder

    def information_headings(self) -> np.ndarray:
        """(K,) the candidate headings (rad) of the information state: 8 evenly spaced for a
        continuous-heading agent (a discrete one overrides this with its own headings)."""
        from .information_state import evenly_spaced_headings

        return evenly_spaced_headings(8)

    def actions(self) -> HeadingActions:
        """The action set (policy output -> heading); default: one value a in [-1, 1], heading a * pi."""
        return ContinuousHeading()

    def reward_config(self) -> RewardConfig:
        """The training env's reward pieces: ``cfg.reward`` when the config has one, else the defaults."""
        reward = self.base_setting("reward")
        return reward if reward is not None else RewardConfig()

    # ---- training (the Trainer protocol) ------------------------------------------------------
    def config_dict(self) -> dict:
        """The checked config as plain data, less the fields their record rule leaves out
        (``configs.config_to_dict``: a default config keeps the keys of the committed manifests)."""
        check_config(self.cfg)
        return config_to_dict(self.cfg)

    def training_env_spec(self, env_spec: EnvSpec) -> EnvSpec:
        """``env_spec`` with the config's ``env_rules`` (``env_rules.EnvRules``) applied, when it has
        them: the spec ``make_env`` is given in training (``binding.training_env``)."""
        rules = self.base_setting("env_rules")
        return rules.training_env_spec(env_spec) if rules is not None else env_spec

    def make_env(self, env_spec: EnvSpec, seed: int) -> STEEnv:
        from .env import STEEnv

        return STEEnv(env_spec, self.state_encoder(), self.reward_config(), seed, actions=self.actions())

    @property
    def model_class(self) -> type[BaseAlgorithm]:
        module, _, cls = self.model_path.partition(":")
        return getattr(importlib.import_module(module), cls)

    @abc.abstractmethod
    def build_model(self, vec_env: VecEnv, profile: TrainingProfile, seed: int) -> BaseAlgorithm:
        """A fresh, untrained SB3 model of this agent's config on ``vec_env`` (CPU, ``seed``)."""

    def learn(self, env_name: str, profile: str, out_dir: Path, seed: int = 0, progress: bool = True,
              empty_buffer: bool = False) -> Path:
        """Train on ``env_name`` (a preset name, alias or .toml path) under the named profile; returns
        the training folder (resumes an interrupted one; ``empty_buffer``: one without its replay
        buffer too, recorded in its manifest)."""
        from ...envs import load_env
        from .profiles import get_profile
        from .training import train

        return train(self, load_env(env_name), get_profile(profile), seed, out_dir, progress=progress,
                     empty_buffer=empty_buffer)

    # ---- evaluation ---------------------------------------------------------------------------
    def checkpoint_objects(self) -> dict[str, Any]:
        """A value from code for every entry of a checkpoint's saved data that SB3 would unpickle (SB3's
        ``custom_objects``; ``model_file.load_model`` refuses a pickled entry missing here, so loading
        runs no code from the file): the spaces (``observation_space``, ``action_space.space()``), the
        model class's classes (``LearnerModel.checkpoint_classes``: named by module path in the file, so a module
        move would break every older checkpoint; else the policy of ``policy_alias`` and SB3's
        ``ReplayBuffer``), ``train_freq`` (the config's, else the model class's default), ``None`` for
        what SB3 rebuilds on loading or at the next ``learn`` (``REBUILT_ON_LOAD`` and the model class's
        ``LearnerModel.checkpoint_rebuilt``) and, for an agent that overrides this, config objects it rebuilds from
        the manifest's config (CIG-RL's ``curiosity_cfg``).  Called after ``cfg`` is the manifest's."""
        import inspect

        from stable_baselines3.common.buffers import ReplayBuffer

        model_class = self.model_class
        classes, model_rebuilt = declared_by(model_class)  # ``learner_model.LearnerModel``'s declarations
        if "policy_class" not in classes:
            classes["policy_class"] = model_class.policy_aliases[self.policy_alias]
        classes.setdefault("replay_buffer_class", ReplayBuffer)
        train_freq = self.base_setting("train_freq")
        if train_freq is None:
            train_freq = inspect.signature(model_class.__init__).parameters["train_freq"].default
        rebuilt = (*self.REBUILT_ON_LOAD, *model_rebuilt)
        return {"observation_space": self.observation_space(), "action_space": self.actions().space(),
                "train_freq": train_freq, **dict.fromkeys(rebuilt), **classes}

    def observation_space(self):
        """The training env's observation space: the encoder's values in [0, 1] (``env.observation_space``)."""
        from .env import observation_space

        return observation_space(self.state_encoder().dim)

    def _load_checkpoint(self, checkpoint: str | Path) -> None:
        from .model_file import load_model

        directory = resolve_checkpoint(checkpoint)
        snapshot = snapshot_steps_of(checkpoint)  # a snapshot file: the model at S env steps
        model_file = directory / MODEL_NAME if snapshot is None else snapshot_path(directory, snapshot)
        model_bytes = model_file.read_bytes()
        manifest = verified_manifest(directory, self.name, model_bytes, snapshot)
        try:
            cfg = config_from_dict(self.config_class, manifest["agent_config"])
            check_config(cfg)
            variant = manifest["variant"]
        except (KeyError, TypeError, ValueError) as err:
            raise CheckpointError(f"{directory}/{MODEL_NAME} has no usable {self.name} config ({err}); it was "
                                  "written by an incompatible ste-bench version: retrain it") from None
        self.cfg, self.variant = cfg, variant
        # No code from the file runs: every pickled entry comes from checkpoint_objects (model_file).
        at = manifest if snapshot is None else {**manifest, "env_steps": snapshot}  # a snapshot's own step count
        model = load_model(self.model_class, model_bytes, model_file, self.checkpoint_objects(), at)
        # Parallelism is across episodes (one process per core), never inside one forward pass.
        import torch

        torch.set_num_threads(1)
        self.manifest = manifest
        self.checkpoint = str(directory)
        self.snapshot = snapshot
        self.policy = model.policy
        self.policy.set_training_mode(False)
        from stable_baselines3.sac.policies import SACPolicy

        gaussian = isinstance(self.policy, SACPolicy)  # its actor is SAC's squashed Gaussian
        if self.action != "deterministic" and not gaussian:
            raise ValueError(f"action={self.action!r} needs a policy with a Gaussian actor (SAC); the "
                             f"{type(self.policy).__name__} of {directory} has none: use action=deterministic")
        if self.action == "circular_mean" and not isinstance(self.actions(), ContinuousHeading):
            raise ValueError(f"action='circular_mean' needs the continuous heading a * pi; {self.name}'s actions "
                             f"are {type(self.actions()).__name__}: use action=deterministic or stochastic")

    def config(self) -> dict:
        out = {"agent_config": config_to_dict(self.cfg), "variant": self.variant}
        if self.manifest is not None:
            m = self.manifest
            out["checkpoint"] = {"model_sha256": m["model_sha256"], "profile": m["profile"]["name"],
                                 "seed": m["seed"], "env": m["env"]["name"], "env_steps": m["env_steps"]}
            if self.snapshot is not None:  # the model at S env steps (``snapshots/model-<S>.zip``)
                out["checkpoint"].update(model_sha256=m[SNAPSHOTS_KEY][str(self.snapshot)],
                                         env_steps=self.snapshot, snapshot=True)
        out.update(config_to_dict(EvalOptions(action=self.action, feasible=self.feasible)))  # only those set
        return out

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        super().reset(task, rng)
        if self.policy is None:
            raise CheckpointError(f"{self.name} needs a trained model: pass --checkpoint PATH (see `ste-bench train`)")
        self.encoder = self.state_encoder()
        self.encoder.reset(task)
        self._last_heading = None
        if self.action == "stochastic":  # draws from rng only then: the default leaves it untouched
            import torch as th

            self._sampler = th.Generator().manual_seed(int(rng.integers(2**63)))

    def act(self, obs: Observation) -> float:
        # last_heading: the heading returned last (what the training env passes: the one taken), for
        # encoders that feed the previous move (CIG-RL's ``prev_move`` variant); ignored by the others.
        state = self.encoder.encode(obs.belief, obs.position, last_heading=self._last_heading)
        if self.action == "deterministic":
            mask = self.action_mask(obs)
            action = self.policy_action(state) if mask is None else self.policy_action(state, mask)
        elif self.action == "stochastic":
            action = self.sample_action(state)
        else:
            action = self.circular_mean_action(state)
        heading = self.heading_of(action)
        if self.feasible:
            heading = nearest_feasible_heading(self.task, obs.position, heading)
        self._last_heading = heading
        return heading

    def action_mask(self, obs: Observation) -> np.ndarray | None:
        """The actions the deterministic policy may choose at ``obs`` (a bool array over a discrete
        action set), or None: every action (the default; ``DQNPlanner`` masks the headings that leave)."""
        return None

    def policy_action(self, state: np.ndarray) -> np.ndarray:
        """The policy's deterministic action for one observation, as the policy outputs it: SB3's
        ``policy._predict`` (the actor's squashed a in [-1, 1] for SAC / TD3, the greedy index for DQN),
        without ``policy.predict``'s rescaling to the action space's bounds (a no-op in exact arithmetic
        for [-1, 1], but not bit for bit)."""
        import torch as th

        with th.no_grad():
            action = self.policy._predict(th.as_tensor(state).unsqueeze(0), deterministic=True)
        return action.cpu().numpy()[0]

    def actor_distribution(self, state: np.ndarray):
        """The actor's pre-squash Gaussian for one observation: (mean, log_std) tensors of shape
        (1, action_dim), from SB3's ``actor.get_action_dist_params`` without gradients."""
        import torch as th

        with th.no_grad():
            mean, log_std, _ = self.policy.actor.get_action_dist_params(th.as_tensor(state).unsqueeze(0))
        return mean, log_std

    def sample_action(self, state: np.ndarray) -> np.ndarray:
        """One draw from the actor's distribution for one observation (``action="stochastic"``): SB3's
        squashed Gaussian, tanh(mean + std * noise), mean and log-std from ``actor_distribution``, the
        standard normal noise from this episode's generator (``reset``) rather than torch's global
        one, so the draws depend only on the episode's planner rng."""
        import torch as th

        mean, log_std = self.actor_distribution(state)
        with th.no_grad():
            noise = th.randn(mean.shape, generator=self._sampler, dtype=mean.dtype)
            action = th.tanh(mean + log_std.exp() * noise)
        return action.cpu().numpy()[0]

    def circular_mean_action(self, state: np.ndarray) -> np.ndarray:
        """The action whose heading is the circular mean of the actor's heading distribution
        (``action="circular_mean"``), deterministic.  With a = tanh(mean + std z), z ~ N(0, 1) and the
        heading theta = pi a (Eq. 9), it returns atan2(E sin theta, E cos theta) / pi in (-1, 1], the
        expectations as means over normal quantiles (``actions.circular_mean_heading_action``)."""
        mean, log_std = self.actor_distribution(state)
        m, s = float(mean.reshape(-1)[0]), float(log_std.exp().reshape(-1)[0])
        return np.array([circular_mean_heading_action(m, s)], dtype=np.float32)

    def heading_of(self, action) -> float:
        """The heading (rad) of one policy action: the action set's rule, the one the training env uses."""
        return self.actions().heading(action)

    def __deepcopy__(self, memo):
        # The runner deep-copies a planner for its warm-up; sharing the (read-only at evaluation) policy
        # is cheaper than copying torch modules and keeps one set of weights per process.  The
        # per-episode encoder and sampler are not shared (``reset`` makes fresh ones).
        new = type(self).__new__(type(self))
        new.__dict__.update({k: v for k, v in self.__dict__.items() if k not in ("encoder", "_sampler")})
        new._sampler = None
        return new

    def save(self, path: Path) -> None:
        """Copy the loaded checkpoint (model, manifest, training log) into the folder ``path``."""
        import shutil

        if self.checkpoint is None:
            raise CheckpointError(f"nothing to save: this {self.name} planner holds no trained model")
        if self.snapshot is not None:
            raise CheckpointError(f"this {self.name} planner holds the snapshot at {self.snapshot} env steps of "
                                  f"{self.checkpoint}; copy that training folder instead")
        dest = Path(path)
        dest.mkdir(parents=True, exist_ok=True)
        for name in (MODEL_NAME, MANIFEST_NAME, LOG_NAME):
            src = Path(self.checkpoint) / name
            if src.exists():
                shutil.copy2(src, dest / name)

    @classmethod
    def load(cls, path: Path) -> SB3Planner:
        return cls(checkpoint=str(path))


__all__ = ["SB3Planner"]
