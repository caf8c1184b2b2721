"""Train a learned planner under a named profile, with checkpoints, a training log and resume.

``train(trainer, env, profile, seed, out)`` writes ``OUT/train/<env>/<agent>[__<variant>]/<profile>-seed<S>/``
(see ``checkpoint.py`` for the files).  Every ``profile.checkpoint_every`` env steps the model, the
replay buffer and the manifest are saved atomically, so an interruption loses at most one interval.
Running the same command again resumes from the last checkpoint: the model, its optimisers, the
curiosity networks and the replay buffer are restored, the training log is cut back to the
checkpoint's episode count, and the scenario stream restarts at the first episode the checkpoint did
not finish.  A resumed run is a faithful continuation, not a bit-identical replay of an uninterrupted
one (the torch and SB3 generators are not restored mid-stream).

A different config, profile or seed in an existing folder is refused (nothing is touched), and so is a
second training into a folder another one holds (``training_lock``).  The model loads without running
code from model.zip (``model_file.load_model``); the replay buffer is SB3's pickle, so resuming trusts
the folder (a warning says so).
"""

from __future__ import annotations

import csv
import errno
import hashlib
import json
import math
import sys
import time
from dataclasses import astuple, dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv

from ... import protocol, provenance
from ...config_records import recorded_field, when_absent_values
from ...envs import EnvSpec
from ...runner import records
from .binding import binding_difference, training_binding, training_dir, training_env
from .checkpoint import (
    BUFFER_LOST_KEY,
    BUFFER_NAME,
    LOG_NAME,
    MANIFEST_NAME,
    MODEL_NAME,
    SCHEMA,
    SNAPSHOT_DIR,
    SNAPSHOTS_KEY,
    CheckpointError,
    read_manifest,
    sha256_file,
    snapshot_path,
)
from .learner_model import episode_log_values
from .profiles import TrainingProfile, snapshot_steps

if TYPE_CHECKING:
    import gymnasium as gym
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecEnv

@dataclass(frozen=True)
class LogRow:
    """One row of ``train_log.csv``, a finished training episode: its fields are the columns, in order.

    A column added after logs were committed says what the rows written before it hold, with the
    record rule of a config field (``config_records.recorded_field(..., when_absent=...)``): a resumed
    log in the older layout gains the column, that value in its old rows (``_cut_log``).

    Attributes:
        episode, env_steps, grad_steps, wall_s: counters at the episode's end (wall_s: s of training).
        scenario_id, return_e, length, success, reason, error_m: the episode (training-branch scenario,
            extrinsic return, steps, success, end reason, final estimate error in m).
        r_a_mean, fwd_loss, inv_loss, ent_coef, q_min, q_max: the model's own quantities
            (``learner_model.EpisodeLogValues``; NaN where it has none).
    """

    episode: int
    env_steps: int
    grad_steps: int
    wall_s: float
    scenario_id: int
    return_e: float
    length: int
    success: int
    reason: str
    error_m: float
    r_a_mean: float
    fwd_loss: float
    inv_loss: float
    ent_coef: float
    q_min: float = recorded_field(math.nan, when_absent=math.nan)  # added after logs were committed (SAC)
    q_max: float = recorded_field(math.nan, when_absent=math.nan)


LOG_COLUMNS = tuple(f.name for f in fields(LogRow))
#: The columns a committed log may lack, with the value its rows mean by them (``LogRow``'s record rule).
ADDED_LOG_COLUMNS = when_absent_values(LogRow)
#: The older layout: the columns before those added (they are added at the end).
PREVIOUS_LOG_COLUMNS = tuple(c for c in LOG_COLUMNS if c not in ADDED_LOG_COLUMNS)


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

    def training_env_spec(self, env: EnvSpec) -> EnvSpec:
        """``env`` with the agent's own episode rules (``env_rules.EnvRules``; ``env`` when it has none).
        Optional: ``binding.training_env`` treats a Trainer without it as having none."""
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
        if self.model.num_timesteps in run.snapshot_due:
            run.save_snapshot(self.model)  # before the checkpoint of the same step, which records it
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
        #: Snapshots still to take, and those taken ({env steps as text: sha256}); the manifest of the
        #: next checkpoint records them.
        self.snapshots = {k: v for k, v in manifest.get(SNAPSHOTS_KEY, {}).items()
                          if int(k) <= self.last_checkpoint_step}
        self.snapshot_due = {s for s in snapshot_steps(profile) if s > self.last_checkpoint_step}
        _drop_stale_snapshots(directory, self.snapshots)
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
        own = episode_log_values(model)  # the model's columns (NaN where it has no such quantity)
        row = LogRow(self.episodes, model.num_timesteps, model._n_updates, f"{self.wall():.3f}",
                     info.get("scenario_id", -1), f"{ret:.6g}", length, int(bool(info.get("is_success", False))),
                     info.get("reason", ""), f"{info.get('error_m', math.nan):.4g}", f"{own.r_a:.6g}",
                     f"{own.fwd:.6g}", f"{own.inv:.6g}", f"{own.ent_coef:.6g}", f"{own.q_min:.6g}",
                     f"{own.q_max:.6g}")  # the values as the log writes them (text where formatted)
        try:
            self._writer.writerow(astuple(row))
        except OSError as err:  # a full disk surfaces when the buffer is flushed: name the file
            raise OSError(err.errno, err.strerror or str(err), str(self.dir / LOG_NAME)) from err

    def save_snapshot(self, model) -> None:
        """The model as it is now, as ``snapshots/model-<env steps>.zip`` (temporary file and rename):
        one point of the training's validation curve (``report.learning_curve``).  Policy and
        optimisers as in model.zip, no replay buffer."""
        steps = int(model.num_timesteps)
        folder = self.dir / SNAPSHOT_DIR
        final, tmp = snapshot_path(self.dir, steps), folder / f"model-{steps}.tmp.zip"
        try:
            folder.mkdir(exist_ok=True)
            model.save(tmp)
            digest = sha256_file(tmp)
        except (OSError, RuntimeError) as err:
            tmp.unlink(missing_ok=True)
            if isinstance(err, RuntimeError) and not _is_write_failure(err):
                raise
            raise OSError(getattr(err, "errno", None) or errno.EIO, getattr(err, "strerror", None) or str(err),
                          str(final)) from err
        tmp.replace(final)
        self.snapshots[str(steps)] = digest
        self.snapshot_due.discard(steps)

    def save_checkpoint(self, model, status: str) -> None:
        """Model, replay buffer and manifest, each written to a temporary name first and renamed only
        when all three are written, so a failed write (a full disk) leaves the previous checkpoint
        whole, names the file it was writing (``OSError.filename``) and leaves no temporary file."""
        tmp_model, tmp_buf = self.dir / "model.tmp.zip", self.dir / "replay_buffer.tmp.pkl"
        tmp_manifest = self.dir / (MANIFEST_NAME + ".tmp")
        writing = self.dir / LOG_NAME
        try:
            self._log.flush()
            writing = self.dir / MODEL_NAME
            model.save(tmp_model)
            if status != "complete":
                writing = self.dir / BUFFER_NAME
                model.save_replay_buffer(tmp_buf)
            env = self.vec_env.envs[0].unwrapped
            wall = self.wall()
            manifest = {
                **self.manifest, "status": status, "env_steps": int(model.num_timesteps),
                "grad_steps": int(model._n_updates), "episodes": self.episodes, "wall_time_s": round(wall, 3),
                "env_steps_per_s": round(model.num_timesteps / wall, 2) if wall > 0 else None,
                "grad_steps_per_s": round(model._n_updates / wall, 2) if wall > 0 else None,
                "scenario_stream": {"seed": env.train_seed, "next_episode": self.episodes},
                **({SNAPSHOTS_KEY: dict(self.snapshots)} if self.snapshots else {}),
                "model_sha256": sha256_file(tmp_model), "updated": provenance.now_iso(),
            }
            writing = self.dir / MANIFEST_NAME
            tmp_manifest.write_text(json.dumps(manifest, indent=2, sort_keys=False, default=str) + "\n")
        except (OSError, RuntimeError) as err:
            for tmp in (tmp_model, tmp_buf, tmp_manifest):
                tmp.unlink(missing_ok=True)
            if isinstance(err, RuntimeError) and not _is_write_failure(err):
                raise
            raise OSError(getattr(err, "errno", None) or errno.EIO, getattr(err, "strerror", None) or str(err),
                          str(writing)) from err
        tmp_model.replace(self.dir / MODEL_NAME)
        if status != "complete":
            tmp_buf.replace(self.dir / BUFFER_NAME)
        else:
            (self.dir / BUFFER_NAME).unlink(missing_ok=True)  # a finished run needs no buffer; the largest file
        tmp_manifest.replace(self.dir / MANIFEST_NAME)
        self.manifest = manifest
        self.last_checkpoint_step = int(model.num_timesteps)

    def stamp(self, status: str, note: str) -> None:
        """Record how this invocation ended in the manifest (``failed`` / ``interrupted``), the last
        checkpoint's fields kept; best effort (on a full disk even this small write may fail)."""
        try:
            provenance.write_json_atomic(self.dir / MANIFEST_NAME, {**self.manifest, "status": status, "note": note,
                                                                     "updated": provenance.now_iso()})
        except OSError:
            pass

    def close(self) -> None:
        try:
            self._log.close()
        except OSError:  # the rows are flushed at every checkpoint; an error on the way out says more
            pass
        self.bar.close()


def _drop_stale_snapshots(directory: Path, kept: dict) -> None:
    """Remove the snapshot files the resume point does not record (taken after the last checkpoint by
    an interrupted run; the resumed run takes them again)."""
    folder = directory / SNAPSHOT_DIR
    if not folder.is_dir():
        return
    for path in folder.glob("model-*.zip"):
        if path.name not in {snapshot_path(directory, int(k)).name for k in kept}:
            path.unlink(missing_ok=True)


def _is_write_failure(err: RuntimeError) -> bool:
    """torch reports a failed write of a tensor file (a full disk) as a RuntimeError."""
    text = str(err).lower()
    return "write" in text and "fail" in text


def _check_log(path: Path) -> None:
    """Refuse a training log that training would not write into: a symbolic link (rows would land
    outside the folder) or a file that is not a ste-bench training log.  Reads only."""
    if path.is_symlink():
        raise CheckpointError(f"{path} is a symbolic link (to {path.readlink()}); a training writes only its own "
                              "files: replace it with the file itself, or move it away and rerun")
    if path.exists():
        with open(path, encoding="utf-8", errors="replace") as fh:
            header = fh.readline()
        if header.strip() not in (",".join(LOG_COLUMNS), ",".join(PREVIOUS_LOG_COLUMNS)):
            raise CheckpointError(f"{path} is not a ste-bench training log; move it away and rerun")


def _cut_log(path: Path, episodes: int) -> None:
    """Keep the header and the first ``episodes`` rows (rows after the last checkpoint are replayed).
    A log in the previous layout (``PREVIOUS_LOG_COLUMNS``) gets the current header and, in its kept
    rows, each added column's ``when_absent`` value (NaN), so every row of the file has the same columns."""
    _check_log(path)
    if not path.exists():
        path.write_text(",".join(LOG_COLUMNS) + "\n")
        return
    lines = path.read_text().splitlines(keepends=True)
    kept = lines[: episodes + 1]
    if kept and not kept[-1].endswith("\n"):
        kept = kept[:-1]  # a row cut by the interruption
    if kept and kept[0].strip() == ",".join(PREVIOUS_LOG_COLUMNS):
        pad = "".join(f",{value:.6g}" for value in ADDED_LOG_COLUMNS.values())  # as log_episode writes NaN
        kept = [",".join(LOG_COLUMNS) + "\n"] + [row.rstrip("\r\n") + pad + "\n" for row in kept[1:]]
    path.write_text("".join(kept))


def training_lock(directory: Path):
    """Hold the training folder (its ``.ste-bench.lock``, the flock of results folders): one writer per
    folder; a second ``train`` into it is refused at once and changes nothing."""
    from ...runner.locks import exclusive

    return exclusive(Path(directory) / records.LOCK_NAME, lambda: CheckpointError(
        f"another ste-bench train is writing into {directory} (it holds {records.LOCK_NAME}); wait for it to "
        "finish, or train into another --out (nothing was changed)"))


def _bound_manifest(directory: Path, binding: dict) -> dict | None:
    """The folder's manifest (None for none) after checking that it is bound to ``binding``."""
    manifest = read_manifest(directory)
    if manifest is not None:
        diff = binding_difference(manifest, binding)
        if diff:
            raise CheckpointError(f"{directory} holds a training with a different {diff}; "
                                  "use another --out, --seed or --variant (nothing was changed)")
    return manifest


def _already_trained(directory: Path, manifest: dict | None) -> bool:
    if manifest is not None and manifest.get("status") == "complete":
        print(f"{directory}: already trained ({manifest['env_steps']} env steps); nothing to do", file=sys.stderr)
        return True
    return False


def _resume(trainer: Trainer, directory: Path, manifest: dict, vec_env, empty_buffer: bool = False):
    """The model of the folder's last checkpoint with its replay buffer, on ``vec_env``.

    A folder without its replay buffer (it is not committed) is refused unless ``empty_buffer``: the
    continuation would learn from an empty buffer, a different training.  Allowed, the manifest's
    ``buffer_lost_at`` lists the env steps where that happened, and every reader of the folder can say so.

    The model loads as for evaluation, running no code from model.zip (``model_file.load_model``).
    The replay buffer is a pickle (SB3's ``save_replay_buffer``): unpickling it can run code, so
    resuming trusts the folder, and says so.  Every check (the log, the model, the buffer) comes before
    the first change to the folder.

    Raises:
        CheckpointError: the log is not the folder's own, model.zip or replay_buffer.pkl cannot be
            loaded, or the buffer is missing and ``empty_buffer`` is false (one line naming the file).
    """
    from .model_file import load_model

    _check_log(directory / LOG_NAME)
    model_path = directory / MODEL_NAME
    model_bytes = model_path.read_bytes()
    if manifest.get("model_sha256") != hashlib.sha256(model_bytes).hexdigest():
        raise CheckpointError(f"{model_path} does not match its manifest (sha256): the file is corrupt or was "
                              "replaced; delete the folder to retrain from scratch")
    model = load_model(trainer.model_class, model_bytes, model_path, trainer.checkpoint_objects(), manifest)
    model.set_env(vec_env)
    buffer = directory / BUFFER_NAME
    if buffer.is_symlink():
        raise CheckpointError(f"{buffer} is a symbolic link; a training reads only its own files: move it away "
                              "and rerun with --resume-empty-buffer")
    if buffer.exists():
        try:
            model.load_replay_buffer(buffer)
        except Exception as err:  # pickle and SB3 raise many types for a damaged file
            text = (str(err).strip().splitlines() or [""])[0][:200]
            raise CheckpointError(f"{buffer} cannot be read ({type(err).__name__}: {text}); delete it and rerun "
                                  "with --resume-empty-buffer, or delete the folder to retrain") from None
        print(f"warning: resumed with the replay buffer {buffer}, a pickle (SB3's format): unpickling can run "
              "code, so resume only a training folder you trust", file=sys.stderr)
    elif not empty_buffer:
        raise CheckpointError(f"{directory} has no {BUFFER_NAME} (it is not committed), so resuming would not "
                              "continue the same training: rerun with --resume-empty-buffer to go on with an empty "
                              "buffer (the manifest records it, under the key buffer_lost_at), or delete the folder "
                              "to retrain from scratch")
    else:
        manifest.setdefault(BUFFER_LOST_KEY, []).append(int(manifest.get("env_steps", 0)))
        print(f"warning: {directory} has no {BUFFER_NAME}; resuming with an empty replay buffer at "
              f"{manifest['env_steps']} env steps (recorded in the manifest)", file=sys.stderr)
    model._last_obs = None  # forces a reset: the interrupted episode is restarted
    return model


def train(trainer: Trainer, env: EnvSpec, profile: TrainingProfile, seed: int, out_root: str | Path,
          progress: bool = True, empty_buffer: bool = False) -> Path:
    """Train (or resume) ``trainer`` on ``env`` under ``profile``; returns the training folder.

    ``trainer`` is a ``Trainer``: ``name``, ``variant``, ``config_dict()``,
    ``make_env(env_spec, seed)`` (a gymnasium env whose ``unwrapped`` has ``train_seed`` /
    ``episode_index``), ``build_model(vec_env, profile, seed)``, ``model_class`` and
    ``checkpoint_objects()`` (for loading).  Everything that can be refused (the config, the seed, a
    folder bound to another config, the env and the model of a fresh run) is checked or built before
    the folder is created, so a refused training leaves nothing on disk.  One writer per folder: the
    run holds the folder's lock (``training_lock``) from its first write to its end, and checks the
    folder again once it holds it.  A failure stamps the manifest ``failed`` (Ctrl-C / SIGTERM:
    ``interrupted``) with a ``note``, the last checkpoint kept as the resume point; a kill leaves it
    ``running``.

    Raises:
        ValueError: an invalid config or seed (``CheckpointError``: a folder bound to another config or
            held by another training, an unreadable checkpoint, replay buffer or log).
        OSError: a file cannot be written (a full disk); ``filename`` names it, no temporary file is left.
    """
    if not (isinstance(seed, int) and seed >= 0):
        raise ValueError(f"training seed {seed!r} must be an integer >= 0")
    env = training_env(trainer, env, profile)
    directory = training_dir(out_root, env.name, trainer.name, trainer.variant, profile.name, seed)
    binding = training_binding(trainer, env, profile, seed)
    manifest = _bound_manifest(directory, binding)
    if _already_trained(directory, manifest):
        return directory
    gym_env = trainer.make_env(env, seed)
    vec_env = DummyVecEnv([lambda: gym_env])
    fresh = manifest is None or not (directory / MODEL_NAME).exists()
    model = trainer.build_model(vec_env, profile, seed) if fresh else None  # before the folder: refused, none left
    created = not directory.exists()
    directory.mkdir(parents=True, exist_ok=True)
    with training_lock(directory):
        try:
            manifest = _bound_manifest(directory, binding)  # again: another run may have written it meanwhile
            if _already_trained(directory, manifest):
                return directory
            if manifest is None or not (directory / MODEL_NAME).exists():
                if model is None:
                    model = trainer.build_model(vec_env, profile, seed)
                manifest = {**binding, "schema": SCHEMA, "protocol": protocol.record(), "status": "running",
                            "created": provenance.now_iso(),
                            "git_commit": provenance.git_commit(), "versions": _versions(), "env_steps": 0,
                            "grad_steps": 0, "episodes": 0, "wall_time_s": 0.0, "resumes": 0}
                _cut_log(directory / LOG_NAME, 0)
                # Bind the folder to this config now, so a different one is refused even before the first checkpoint.
                provenance.write_json_atomic(directory / MANIFEST_NAME, manifest)
            else:
                model = _resume(trainer, directory, manifest, vec_env, empty_buffer)
                manifest.pop("note", None)
                manifest["resumes"] = int(manifest.get("resumes", 0)) + 1
                manifest["git_commit_resume"] = provenance.git_commit()
                _cut_log(directory / LOG_NAME, int(manifest.get("episodes", 0)))
            _learn(model, directory, profile, manifest, vec_env, seed, progress)
        except BaseException:
            if created:
                _remove_if_empty(directory)  # while holding the lock: no other run is using the folder
            raise
    return directory


def _learn(model, directory: Path, profile: TrainingProfile, manifest: dict, vec_env, seed: int,
           progress: bool) -> None:
    """Run ``model`` to the profile's budget from where the manifest says, checkpointing on the way."""
    gym_env = vec_env.envs[0]
    gym_env.unwrapped.train_seed, gym_env.unwrapped.episode_index = seed, int(manifest.get("episodes", 0))
    run = _Run(directory, profile, manifest, vec_env, progress)
    # The space the failed stamp needs, held until the run ends: a training that fills the disk still ends
    # "failed", never "running" (provenance.reserve_space).
    provenance.reserve_space(directory / MANIFEST_NAME, manifest)
    try:
        remaining = profile.total_steps - model.num_timesteps
        if remaining > 0:
            model.learn(total_timesteps=remaining, callback=_TrainingCallback(run), reset_num_timesteps=False,
                        progress_bar=False)
        run.save_checkpoint(model, status="complete")
    except KeyboardInterrupt:  # Ctrl-C / SIGTERM: the checkpoint already on disk stays the resume point
        run.stamp("interrupted", f"interrupted {provenance.now_iso()}; rerun the same command to resume")
        raise
    except Exception as err:
        text = (str(err).strip().splitlines() or [""])[0][:300]
        run.stamp("failed", f"{type(err).__name__}: {text}; rerun the same command to resume from the last "
                            "checkpoint")
        raise
    finally:
        run.close()
        provenance.release_space(directory / MANIFEST_NAME)


def _remove_if_empty(directory: Path) -> None:
    """Undo the folder a refused or failed first run created (only when nothing but the lock is in it)."""
    try:
        if all(p.name == records.LOCK_NAME for p in directory.iterdir()):
            (directory / records.LOCK_NAME).unlink(missing_ok=True)
            directory.rmdir()
    except OSError:
        pass


def _versions() -> dict:
    import gymnasium
    import stable_baselines3
    import torch

    return {**provenance.versions(), "torch": torch.__version__, "stable_baselines3": stable_baselines3.__version__,
            "gymnasium": gymnasium.__version__, "torch_threads": torch.get_num_threads()}
