"""Train a learned planner under a named profile, with checkpoints, a training log and resume.

``train(trainer, env, profile, seed, out)`` writes ``OUT/train/<env>/<agent>[__<variant>]/<profile>-seed<S>/``
(see ``checkpoint.py`` for the files).  Every ``profile.checkpoint_every`` env steps the model, the
replay buffer and the manifest are saved atomically, so an interruption loses at most one interval.
Running the same command again resumes from the last checkpoint: the model, its optimisers, the
curiosity networks and the replay buffer are restored, the training log is cut back to the
checkpoint's episode count, and the scenario stream restarts at the first episode the checkpoint did
not finish.  A resumed run is a faithful continuation, not a bit-identical replay of an uninterrupted
one (the torch and SB3 generators are not restored mid-stream).

A different config, profile or seed in an existing folder is refused (nothing is touched).
"""

from __future__ import annotations

import csv
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv

from ... import provenance
from ...envs import EnvSpec
from ...runner import records
from .binding import training_binding, training_dir
from .checkpoint import (
    BUFFER_NAME,
    LOG_NAME,
    MANIFEST_NAME,
    MODEL_NAME,
    SCHEMA,
    CheckpointError,
    read_manifest,
    sha256_file,
)
from .profiles import TrainingProfile

if TYPE_CHECKING:
    import gymnasium as gym
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecEnv

LOG_COLUMNS = ("episode", "env_steps", "grad_steps", "wall_s", "scenario_id", "return_e", "length", "success",
               "reason", "error_m", "r_a_mean", "fwd_loss", "inv_loss", "ent_coef")


class Trainer(Protocol):
    """What ``training.train`` needs of an agent (``SB3Planner`` provides all of it but ``build_model``)."""

    @property
    def name(self) -> str:
        """Agent name: the manifest's ``agent`` and a training-folder component."""
        ...

    @property
    def variant(self) -> str:
        """Variant name: a training-folder component (``<agent>__<variant>``)."""
        ...

    def config_dict(self) -> dict:
        """The checked config as plain data (stored in the manifest; a folder is bound to it)."""
        ...

    def make_env(self, env_spec: EnvSpec, seed: int) -> gym.Env:
        """The training env; its ``unwrapped`` has ``train_seed`` and ``episode_index`` (``STEEnv``)."""
        ...

    def build_model(self, vec_env: VecEnv, profile: TrainingProfile, seed: int) -> BaseAlgorithm:
        """A fresh SB3 algorithm on ``vec_env`` with the profile's buffer, batch and warm-up."""
        ...

    @property
    def model_class(self) -> type[BaseAlgorithm]:
        """The SB3 class whose ``load`` reads the checkpoints ``build_model``'s models write."""
        ...

    def checkpoint_objects(self) -> dict[str, Any]:
        """SB3 ``custom_objects`` for loading this agent's checkpoints (``SB3Planner.checkpoint_objects``)."""
        ...


class _TrainingCallback(BaseCallback):
    """Per-episode log rows, periodic checkpoints, the episode budget and a progress bar."""

    def __init__(self, run: _Run):
        super().__init__()
        self.run = run
        self._ret = 0.0
        self._len = 0

    def _on_step(self) -> bool:
        run = self.run
        info = self.locals["infos"][0]
        self._ret += float(self.locals["rewards"][0])
        self._len += 1
        if self.locals["dones"][0]:
            run.log_episode(self.model, info, self._ret, self._len)
            self._ret, self._len = 0.0, 0
        if self.model.num_timesteps - run.last_checkpoint_step >= run.profile.checkpoint_every:
            run.save_checkpoint(self.model, status="running")
        run.bar.update(1)
        if run.profile.max_episodes and run.episodes >= run.profile.max_episodes:
            return False
        return True


class _Run:
    """State of one training invocation (folder, log file, counters, timing)."""

    def __init__(self, directory: Path, profile: TrainingProfile, manifest: dict, vec_env, progress: bool):
        self.dir, self.profile, self.manifest, self.vec_env = directory, profile, manifest, vec_env
        self.episodes = int(manifest.get("episodes", 0))
        self.wall_before = float(manifest.get("wall_time_s", 0.0))
        self.t0 = time.perf_counter()
        self.last_checkpoint_step = int(manifest.get("env_steps", 0))
        self._log = open(directory / LOG_NAME, "a", newline="")
        self._writer = csv.writer(self._log)
        from tqdm import tqdm

        self.bar = tqdm(total=profile.total_steps, initial=self.last_checkpoint_step, unit="step",
                        desc=f"train {manifest['agent']} on {manifest['env']['name']} ({profile.name})",
                        file=sys.stderr, disable=not progress or not sys.stderr.isatty(), dynamic_ncols=True)

    def wall(self) -> float:
        return self.wall_before + time.perf_counter() - self.t0

    def log_episode(self, model, info: dict, ret: float, length: int) -> None:
        self.episodes += 1
        stats = model.pop_curiosity_stats() if hasattr(model, "pop_curiosity_stats") else {}
        ent = getattr(model, "log_ent_coef", None)
        ent_coef = float(ent.detach().exp()) if ent is not None else float("nan")
        self._writer.writerow([
            self.episodes, model.num_timesteps, model._n_updates, f"{self.wall():.3f}", info.get("scenario_id", -1),
            f"{ret:.6g}", length, int(bool(info.get("is_success", False))), info.get("reason", ""),
            f"{info.get('error_m', math.nan):.4g}", f"{stats.get('r_a', math.nan):.6g}",
            f"{stats.get('fwd', math.nan):.6g}", f"{stats.get('inv', math.nan):.6g}", f"{ent_coef:.6g}",
        ])

    def save_checkpoint(self, model, status: str) -> None:
        """Model, replay buffer and manifest, each written to a temporary name and renamed."""
        self._log.flush()
        tmp_model = self.dir / "model.tmp.zip"
        model.save(tmp_model)
        tmp_model.replace(self.dir / MODEL_NAME)
        if status != "complete":
            tmp_buf = self.dir / "replay_buffer.tmp.pkl"
            model.save_replay_buffer(tmp_buf)
            tmp_buf.replace(self.dir / BUFFER_NAME)
        elif (self.dir / BUFFER_NAME).exists():
            (self.dir / BUFFER_NAME).unlink()  # a finished run needs no buffer; it is the largest file
        env = self.vec_env.envs[0].unwrapped
        wall = self.wall()
        self.manifest.update(
            status=status, env_steps=int(model.num_timesteps), grad_steps=int(model._n_updates),
            episodes=self.episodes, wall_time_s=round(wall, 3),
            env_steps_per_s=round(model.num_timesteps / wall, 2) if wall > 0 else None,
            grad_steps_per_s=round(model._n_updates / wall, 2) if wall > 0 else None,
            scenario_stream={"seed": env.train_seed, "next_episode": self.episodes},
            model_sha256=sha256_file(self.dir / MODEL_NAME), updated=provenance.now_iso(),
        )
        provenance.write_json_atomic(self.dir / MANIFEST_NAME, self.manifest)
        self.last_checkpoint_step = int(model.num_timesteps)

    def close(self) -> None:
        self._log.close()
        self.bar.close()


def _cut_log(path: Path, episodes: int) -> None:
    """Keep the header and the first ``episodes`` rows (rows after the last checkpoint are replayed)."""
    if not path.exists():
        path.write_text(",".join(LOG_COLUMNS) + "\n")
        return
    lines = path.read_text().splitlines(keepends=True)
    if not lines or lines[0].strip() != ",".join(LOG_COLUMNS):
        raise CheckpointError(f"{path} is not a ste-bench training log; move it away and rerun")
    kept = lines[: episodes + 1]
    if kept and not kept[-1].endswith("\n"):
        kept = kept[:-1]  # a row cut by the interruption
    path.write_text("".join(kept))


def train(trainer: Trainer, env: EnvSpec, profile: TrainingProfile, seed: int, out_root: str | Path,
          progress: bool = True) -> Path:
    """Train (or resume) ``trainer`` on ``env`` under ``profile``; returns the training folder.

    ``trainer`` is a ``Trainer``: ``name``, ``variant``, ``config_dict()``,
    ``make_env(env_spec, seed)`` (a gymnasium env whose ``unwrapped`` has ``train_seed`` /
    ``episode_index``), ``build_model(vec_env, profile, seed)`` and ``model_class`` (for loading).
    Everything that can be refused (the config, the seed, a folder bound to another config, the env
    and the model of a fresh run) is checked or built before the folder is created, so a refused
    training leaves nothing on disk.

    Raises:
        ValueError: an invalid config or seed (``CheckpointError``: a folder bound to another config, an
            unreadable checkpoint).
    """
    if not (isinstance(seed, int) and seed >= 0):
        raise ValueError(f"training seed {seed!r} must be an integer >= 0")
    env = env.replace(n_particles=profile.n_particles, max_steps=profile.max_steps)
    directory = training_dir(out_root, env.name, trainer.name, trainer.variant, profile.name, seed)
    binding = training_binding(trainer, env, profile, seed)
    manifest = read_manifest(directory)
    if manifest is not None:
        bound = {k: manifest.get(k) for k in binding}
        diff = records.first_difference(bound, binding)
        if diff:
            raise CheckpointError(f"{directory} holds a training with a different {diff}; "
                                  "use another --out, --seed or --variant (nothing was changed)")
        if manifest.get("status") == "complete":
            print(f"{directory}: already trained ({manifest['env_steps']} env steps); nothing to do", file=sys.stderr)
            return directory
    gym_env = trainer.make_env(env, seed)
    vec_env = DummyVecEnv([lambda: gym_env])
    if manifest is None or not (directory / MODEL_NAME).exists():
        model = trainer.build_model(vec_env, profile, seed)  # before the folder: a refused model leaves none
        directory.mkdir(parents=True, exist_ok=True)
        manifest = {**binding, "schema": SCHEMA, "status": "running", "created": provenance.now_iso(),
                    "git_commit": provenance.git_commit(), "versions": _versions(), "env_steps": 0,
                    "grad_steps": 0, "episodes": 0, "wall_time_s": 0.0, "resumes": 0}
        _cut_log(directory / LOG_NAME, 0)
        # Bind the folder to this config now, so a different one is refused even before the first checkpoint.
        provenance.write_json_atomic(directory / MANIFEST_NAME, manifest)
    else:
        try:
            model = trainer.model_class.load(directory / MODEL_NAME, device="cpu",
                                             custom_objects=trainer.checkpoint_objects())
        except Exception as err:  # SB3 raises many types for a damaged zip
            raise CheckpointError(f"{directory}/{MODEL_NAME} cannot be loaded ({type(err).__name__}: {err}); "
                                  "delete the folder to retrain from scratch") from None
        model.set_env(vec_env)
        if (directory / BUFFER_NAME).exists():
            model.load_replay_buffer(directory / BUFFER_NAME)
        else:
            print(f"warning: {directory} has no {BUFFER_NAME}; resuming with an empty replay buffer", file=sys.stderr)
        model._last_obs = None  # forces a reset: the interrupted episode is restarted
        manifest["resumes"] = int(manifest.get("resumes", 0)) + 1
        manifest["git_commit_resume"] = provenance.git_commit()
        _cut_log(directory / LOG_NAME, int(manifest.get("episodes", 0)))
    gym_env.unwrapped.train_seed, gym_env.unwrapped.episode_index = seed, int(manifest.get("episodes", 0))
    run = _Run(directory, profile, manifest, vec_env, progress)
    status = "running"
    try:
        remaining = profile.total_steps - model.num_timesteps
        if remaining > 0:
            model.learn(total_timesteps=remaining, callback=_TrainingCallback(run), reset_num_timesteps=False,
                        progress_bar=False)
        status = "complete"
    finally:
        # On Ctrl-C the checkpoint already on disk stays the resume point; a finished run saves.
        if status == "complete":
            run.save_checkpoint(model, status="complete")
        run.close()
    return directory


def _versions() -> dict:
    import gymnasium
    import stable_baselines3
    import torch

    return {**provenance.versions(), "torch": torch.__version__, "stable_baselines3": stable_baselines3.__version__,
            "gymnasium": gymnasium.__version__, "torch_threads": torch.get_num_threads()}
