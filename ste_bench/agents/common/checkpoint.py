"""Training checkpoints on disk: one folder per (env, agent, variant, profile, seed).

Layout of a training folder::

    model.zip           the SB3 model (policy, optimisers, curiosity networks): the checkpoint
    manifest.json       config, profile, seed, git commit, versions, wall time, env steps, gradient
                        steps, episodes, status ("running" / "complete"; "failed" or "interrupted"
                        with a "note" when an invocation ended early), sha256 of model.zip
    train_log.csv       one row per training episode (Figs. 5 and 7 of the paper)
    replay_buffer.pkl   the replay buffer at the last checkpoint (for resuming; not committed)
    snapshots/model-<S>.zip   the model at S env steps (``profiles.snapshot_steps``): the points of
                        the validation curve; the manifest's "snapshots" maps each S to its sha256
                        (and "buffer_lost_at" lists the env steps of a resume without the buffer)

Writes are atomic (temporary file + rename), so an interruption leaves the previous checkpoint intact.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

from ...provenance import read_json_file

MODEL_NAME = "model.zip"
MANIFEST_NAME = "manifest.json"
LOG_NAME = "train_log.csv"
BUFFER_NAME = "replay_buffer.pkl"
SCHEMA = 1
SNAPSHOT_DIR = "snapshots"
#: The manifest's {env steps (text): sha256} of the snapshots taken up to its checkpoint.
SNAPSHOTS_KEY = "snapshots"
#: The manifest's list of env steps at which a resume went on without its replay buffer (absent: never).
BUFFER_LOST_KEY = "buffer_lost_at"


class CheckpointError(ValueError):
    """A checkpoint is missing, corrupt or belongs to another agent; the message says what to do."""


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


_SNAPSHOT_NAME = re.compile(r"model-([0-9]+)\.zip")


def snapshot_path(directory: Path, env_steps: int) -> Path:
    """The file of a training folder's snapshot at ``env_steps``."""
    return Path(directory) / SNAPSHOT_DIR / f"model-{int(env_steps)}.zip"


def read_manifest(directory: Path) -> dict | None:
    """The manifest of a training folder, None when there is none; CheckpointError when unreadable."""
    path = Path(directory) / MANIFEST_NAME
    data = read_json_file(path, CheckpointError, "restore it or train into a new --out")
    if data is not None and data.get("schema") != SCHEMA:
        raise CheckpointError(f"{path} is not a ste-bench training manifest (schema {SCHEMA})")
    return data


def snapshot_steps_of(path: str | Path) -> int | None:
    """S of a snapshot file ``<folder>/snapshots/model-<S>.zip``; None for any other path."""
    p = Path(path)
    match = _SNAPSHOT_NAME.fullmatch(p.name)
    return int(match.group(1)) if match and p.parent.name == SNAPSHOT_DIR else None


def resolve_checkpoint(path: str | Path) -> Path:
    """The training folder of ``path`` (the folder itself, its model.zip or one of its snapshots)."""
    p = Path(path)
    if p.is_file() and snapshot_steps_of(p) is not None:
        return resolve_checkpoint(p.parent.parent)
    if p.is_file() and p.name == MODEL_NAME:
        p = p.parent
    if not p.exists():
        raise CheckpointError(f"checkpoint {path} does not exist; train one with `ste-bench train`")
    if not (p / MODEL_NAME).is_file():
        raise CheckpointError(f"{p} has no {MODEL_NAME}; point --checkpoint at a training folder or its model.zip")
    return p


def verified_manifest(directory: Path, agent_name: str, model_bytes: bytes | None = None,
                      snapshot: int | None = None) -> dict:
    """The manifest of a checkpoint folder after checking that it exists, belongs to ``agent_name``
    and that model.zip (``snapshot`` S: ``snapshots/model-<S>.zip``) is the file the manifest recorded
    (sha256; of ``model_bytes`` when given, the bytes the caller then loads, so the file cannot change
    between the check and the load)."""
    manifest = read_manifest(directory)
    if manifest is None:
        raise CheckpointError(f"{directory} has no {MANIFEST_NAME}; it was not written by `ste-bench train`")
    if manifest.get("agent") != agent_name:
        raise CheckpointError(f"checkpoint {directory} was trained for agent {manifest.get('agent')!r}, "
                              f"not {agent_name!r}; use --agent {manifest.get('agent')}")
    if snapshot is None:
        model, recorded = Path(directory) / MODEL_NAME, manifest.get("model_sha256")
    else:
        model = snapshot_path(Path(directory), snapshot)
        recorded = (manifest.get(SNAPSHOTS_KEY) or {}).get(str(snapshot))
        if recorded is None:
            raise CheckpointError(f"{model} is not a snapshot its manifest records (it records "
                                  f"{', '.join(sorted(manifest.get(SNAPSHOTS_KEY) or {}, key=int)) or 'none'}); "
                                  "point at one of those, or at the folder for its final model")
    actual = hashlib.sha256(model_bytes).hexdigest() if model_bytes is not None else sha256_file(model)
    if recorded != actual:
        raise CheckpointError(f"{model} does not match its manifest (sha256 {actual[:12]} != "
                              f"{str(recorded)[:12]}): the file is corrupt or was replaced; restore or retrain it")
    return manifest


def results_label(manifest: dict, eval_env: str, allow_other_env: bool = False) -> str:
    """The results-folder label (``--variant``) of a trained model evaluated on ``eval_env``.

    Its profile, prefixed by its training variant unless default and followed by its seed unless 0
    (``short``, ``wo_curiosity-short``, ``short-seed1``), so results always say which profile produced
    them and two seeds never share a folder.  A model trained on another env is refused unless
    ``allow_other_env``; then the label names the training env (``short-trained_env2``), so it never
    shares a folder with the models trained on ``eval_env``.

    Raises:
        CheckpointError: the model was trained on another env and ``allow_other_env`` is false.
    """
    profile = manifest.get("profile", {}).get("name", "unknown")
    trained = manifest.get("variant", "default")
    label = profile if trained == "default" else f"{trained}-{profile}"
    seed = manifest.get("seed", 0)
    if seed != 0:
        label = f"{label}-seed{seed}"
    trained_env = manifest.get("env", {}).get("name")
    if trained_env != eval_env:
        if not allow_other_env:
            raise CheckpointError(f"the checkpoint was trained on {trained_env}, not {eval_env}: evaluate it with "
                                  f"--env {trained_env}, or pass --allow-other-env to score it on {eval_env} "
                                  f"(its results folder then says trained_{trained_env})")
        label = f"{label}-trained_{trained_env}"
    return label
