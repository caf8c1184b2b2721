"""CIG-RL: curiosity-driven information-guided reinforcement learning (the paper, Sec. IV).

Method card (what the paper gives / what we chose):

* **Learner**: SAC (Table II: FC 256 -> 64 for actor and critics, lr 3e-4, buffer 1e6, batch 256,
  gamma 0.99, automatic entropy tuning), stable-baselines3's, extended in
  ``common/sac_curiosity.py``.  Not given, SB3 defaults kept: tau 0.005, one gradient step per
  env step, target entropy -dim(A) = -1.
* **State** (Eq. 14-15): 3-component weighted GMM over (x, y, q) + particle mean + agent position,
  normalised (``common/encoders.py``; we feed component stds rather than variances).
* **Action**: heading a * pi, a in [-1, 1]; fixed 2 m step.
* **Reward** (Eq. 16-20): ``common/rewards.py``; d in normalised units, evaluated after the move.
* **Curiosity** (Sec. IV-B, IV-D): ``common/curiosity.py``; eta 5, eps 0.8, lr 5e-5, decoupled
  sampling; latent size 32 and hidden width 64 are ours (not given).
* **Training**: scenarios from the TRAIN branch; the env's own stop rule (the evaluation's
  convergence metric) and the training success radius (3 m).

Variants (Tables IV-V): ``default``, ``wo_curiosity_active`` (no curiosity, no active reward),
``wo_curiosity``, ``wo_active_reward`` (step reward = I(p_{t+1}) only), ``wo_pf_variance`` (distance
weight 1 instead of 1/sqrt(tr Cov)), ``wo_decoupled`` (r_a stored in the buffer), and ``eta_<x>``
for any eta (the paper's sensitivity grid: 0.5, 1, 2.5, 5, 10).  "w/o active reward" is our
reading: the paper does not say what replaces Eq. 19 when it is removed; we keep the mutual
information term alone, the reward of information-only DRL planners.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..planner import LearnedPlanner, Observation, Task
from .common.checkpoint import MODEL_NAME, CheckpointError, resolve_checkpoint, verified_manifest
from .common.curiosity_config import CuriosityConfig
from .common.encoders import make_encoder
from .common.rewards import RewardConfig


@dataclass(frozen=True)
class CIGRLConfig:
    """Hyperparameters of CIG-RL (Table II unless noted)."""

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

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> CIGRLConfig:
        d = dict(d)
        d["net_arch"] = tuple(d.get("net_arch", (256, 64)))
        d["curiosity"] = CuriosityConfig(**d.get("curiosity", {}))
        d["reward"] = RewardConfig(**d.get("reward", {}))
        return cls(**d)


def _with(cfg: CIGRLConfig, curiosity: dict | None = None, reward: dict | None = None) -> CIGRLConfig:
    return dataclasses.replace(
        cfg,
        curiosity=dataclasses.replace(cfg.curiosity, **(curiosity or {})),
        reward=dataclasses.replace(cfg.reward, **(reward or {})),
    )


_ACTIVE_OFF = {"distance": False}  # "w/o active reward": I(p_{t+1}) alone
VARIANTS: dict[str, dict] = {
    "default": {},
    "wo_curiosity_active": {"curiosity": {"enabled": False}, "reward": _ACTIVE_OFF},
    "wo_curiosity": {"curiosity": {"enabled": False}},
    "wo_active_reward": {"reward": _ACTIVE_OFF},
    "wo_pf_variance": {"reward": {"variance_adaptive": False}},
    "wo_decoupled": {"curiosity": {"decoupled": False}},
}
ETA_GRID = (0.5, 1.0, 2.5, 5.0, 10.0)


def variant_config(variant: str) -> CIGRLConfig:
    """The config of a named variant (see the module docstring); ``eta_<x>`` sets eta = x."""
    base = CIGRLConfig()
    if variant.startswith("eta_"):
        try:
            eta = float(variant[4:])
        except ValueError:
            raise ValueError(f"variant {variant!r}: eta_<x> needs a number, e.g. eta_2.5") from None
        return _with(base, curiosity={"eta": eta})
    if variant not in VARIANTS:
        known = ", ".join([*VARIANTS, "eta_<x>"])
        raise ValueError(f"unknown cig_rl variant {variant!r}: choose one of {known}")
    return _with(base, **VARIANTS[variant])


class CIGRL(LearnedPlanner):
    """The CIG-RL planner: a trained SAC actor on the GMM belief state.

    Args:
        checkpoint: a training folder (or its model.zip) written by ``ste-bench train``; required to act.
        variant: training variant (used by ``learn``; a loaded checkpoint brings its own).
    """

    name = "cig_rl"

    def __init__(self, checkpoint: str | None = None, variant: str = "default"):
        self.variant = variant
        self.cfg = variant_config(variant)
        self.checkpoint = None
        self.manifest: dict | None = None
        self._actor = None
        if checkpoint is not None:
            self._load_checkpoint(checkpoint)

    # ---- evaluation ---------------------------------------------------------------------------
    def _load_checkpoint(self, checkpoint) -> None:
        directory = resolve_checkpoint(checkpoint)
        manifest = verified_manifest(directory, self.name)
        from .common.sac_curiosity import CuriositySAC

        try:
            model = CuriositySAC.load(directory / MODEL_NAME, device="cpu")
        except Exception as err:  # SB3 raises many types for a damaged zip
            raise CheckpointError(f"{directory}/{MODEL_NAME} cannot be loaded ({type(err).__name__}: {err}); "
                                  "retrain it with `ste-bench train`") from None
        # Parallelism is across episodes (one process per core), never inside one forward pass.
        import torch

        torch.set_num_threads(1)
        try:
            self.cfg = CIGRLConfig.from_dict(manifest["agent_config"])
            self.variant = manifest["variant"]
        except (KeyError, TypeError) as err:
            raise CheckpointError(f"{directory}/manifest.json has no usable cig_rl config ({err}); it was written "
                                  "by an incompatible ste-bench version: retrain it") from None
        self.manifest = manifest
        self.checkpoint = str(directory)
        self._actor = model.actor
        self._actor.set_training_mode(False)
        expected = self._make_encoder().dim
        if int(model.observation_space.shape[0]) != expected:
            raise CheckpointError(f"{directory}: the model expects {model.observation_space.shape[0]} inputs but "
                                  f"the {self.cfg.encoder!r} encoder makes {expected}; retrain the checkpoint")

    def _make_encoder(self):
        """A fresh encoder of the config: the same one in training (``make_env``) and evaluation."""
        if self.cfg.encoder == "gmm":
            return make_encoder("gmm", n_components=self.cfg.gmm_components, n_iter=self.cfg.gmm_iters)
        return make_encoder(self.cfg.encoder)

    def config(self) -> dict:
        out = {"agent_config": self.cfg.to_dict(), "variant": self.variant}
        if self.manifest is not None:
            m = self.manifest
            out["checkpoint"] = {"model_sha256": m["model_sha256"], "profile": m["profile"]["name"],
                                 "seed": m["seed"], "env": m["env"]["name"], "env_steps": m["env_steps"]}
        return out

    def reset(self, task: Task, rng: np.random.Generator) -> None:
        super().reset(task, rng)
        if self._actor is None:
            raise CheckpointError("cig_rl needs a trained model: pass --checkpoint PATH (see `ste-bench train`)")
        self.encoder = self._make_encoder()
        self.encoder.reset(task)

    def act(self, obs: Observation) -> float:
        import torch as th

        state = self.encoder.encode(obs.belief, obs.position)
        with th.no_grad():
            a = self._actor(th.as_tensor(state).unsqueeze(0), deterministic=True)
        return float(a[0, 0]) * math.pi

    def __deepcopy__(self, memo):
        # The runner deep-copies a planner for its warm-up; torch modules copy fine, but sharing the
        # (read-only at evaluation) actor is cheaper and keeps one set of weights per process.
        new = CIGRL.__new__(CIGRL)
        new.__dict__.update({k: v for k, v in self.__dict__.items() if k not in ("encoder",)})
        return new

    # ---- training -----------------------------------------------------------------------------
    def config_dict(self) -> dict:
        return self.cfg.to_dict()

    def make_env(self, env_spec, seed: int):
        from .common.env import STEEnv

        return STEEnv(env_spec, self._make_encoder(), self.cfg.reward, seed)

    @property
    def model_class(self):
        from .common.sac_curiosity import CuriositySAC

        return CuriositySAC

    def build_model(self, vec_env, profile, seed: int):
        from .common.sac_curiosity import CuriositySAC

        cfg = self.cfg
        return CuriositySAC(
            "MlpPolicy", vec_env, curiosity=cfg.curiosity, belief_dim=vec_env.observation_space.shape[0] - 2,
            learning_rate=cfg.learning_rate, buffer_size=profile.buffer_size, batch_size=profile.batch_size,
            learning_starts=profile.learning_starts, gamma=cfg.gamma, tau=cfg.tau, train_freq=cfg.train_freq,
            gradient_steps=cfg.gradient_steps, ent_coef="auto", policy_kwargs={"net_arch": list(cfg.net_arch)},
            seed=seed, device="cpu", verbose=0,
        )

    def learn(self, env_name: str, profile: str, out_dir: Path, seed: int = 0, progress: bool = True) -> Path:
        """Train on ``env_name`` (a preset name, alias or .toml path) under the named profile; returns
        the training folder (resumes an interrupted one)."""
        from ..envs import load_env
        from .common.profiles import get_profile
        from .common.training import train

        return train(self, load_env(env_name), get_profile(profile), seed, out_dir, progress=progress)

    def save(self, path: Path) -> None:
        """Copy the loaded checkpoint (model, manifest, training log) into the folder ``path``."""
        import shutil

        from .common.checkpoint import LOG_NAME, MANIFEST_NAME

        if self.checkpoint is None:
            raise CheckpointError("nothing to save: this cig_rl planner holds no trained model")
        dest = Path(path)
        dest.mkdir(parents=True, exist_ok=True)
        for name in (MODEL_NAME, MANIFEST_NAME, LOG_NAME):
            src = Path(self.checkpoint) / name
            if src.exists():
                shutil.copy2(src, dest / name)

    @classmethod
    def load(cls, path: Path) -> CIGRL:
        return cls(checkpoint=str(path))
