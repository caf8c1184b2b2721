"""Where a learned planner's work lives, worked out once (torch-free).

* ``training_dir`` / ``training_binding``: the training folder of (env, agent, variant, profile, seed)
  and the config it is bound to (``ste-bench train``, the sweep's plan).
* ``bind_checkpoint``: a checkpoint -> the planner config that loads it, the results label its rows go
  under, and so the results folder.  ``ste-bench run``, ``plot-episode`` and the sweep all use it, so the
  other-env refusal and the label rules hold on every path to a checkpoint (``--checkpoint PATH`` and
  ``--config checkpoint=PATH`` alike).  Not a CLI path, and not bound: ``checkpoint=`` of the Python
  API (``make_planner(name, checkpoint=...)``, ``evaluate``'s planner config) loads whatever folder it is
  given; ``scripts/check_reproduces.py`` and ``rescore.py`` replay the config a results folder recorded
  (bound when that run was made), and the figures look checkpoints up under their own env.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ... import provenance
from ...runner import records
from .checkpoint import (
    SNAPSHOTS_KEY,
    CheckpointError,
    read_manifest,
    resolve_checkpoint,
    results_label,
    snapshot_path,
    snapshot_steps_of,
)
from .env_rules import trained_boundary

if TYPE_CHECKING:
    from ...envs import EnvSpec
    from .profiles import TrainingProfile
    from .training import Trainer


def training_dir(out_root: str | Path, env_name: str, agent_name: str, variant: str, profile: str, seed: int) -> Path:
    """``OUT/train/<env>/<agent>[__<variant>]/<profile>-seed<S>``: the results-folder naming of
    ``records.run_dir`` under ``OUT/train``."""
    return records.run_dir(Path(out_root) / "train", env_name, agent_name, variant) / f"{profile}-seed{seed}"


def training_env(trainer: Trainer, env: EnvSpec, profile: TrainingProfile) -> EnvSpec:
    """The spec of ``trainer``'s training env on ``env``: the profile's particle count and episode length,
    then the agent's own episode rules (``trainer.training_env_spec``, its ``env_rules``: a boundary rule,
    a convergence test).  Idempotent: applied to its own result it gives the same spec."""
    env = env.replace(n_particles=profile.n_particles, max_steps=profile.max_steps)
    rules = getattr(trainer, "training_env_spec", None)  # a Trainer written before env rules has none
    return rules(env) if rules is not None else env


def training_binding(trainer: Trainer, env: EnvSpec, profile: TrainingProfile, seed: int) -> dict:
    """The config a training folder is bound to (its manifest's first keys): agent, variant, agent
    config, profile, seed and the training env (``training_env``: the profile's particle count and
    episode length, the agent's episode rules).  A folder whose manifest differs in any of these is
    refused by ``train`` and planned as stale by the sweep."""
    env = training_env(trainer, env, profile)
    return provenance.jsonable({
        "agent": trainer.name, "variant": trainer.variant, "agent_config": trainer.config_dict(),
        "profile": profile.to_dict(), "seed": seed, "env": {"name": env.name, "spec": env.to_dict(),
                                                             "fingerprint": env.fingerprint()},
    })


def binding_difference(manifest: dict, binding: dict) -> str | None:
    """Where a training folder's ``manifest`` differs from ``binding`` (``training_binding``'s), or None:
    the first differing key path over the binding's keys.  A legacy value is an absent key on both
    sides (``configs.config_to_dict``), so a plain comparison is the binding's whole rule."""
    return records.first_difference({k: manifest.get(k) for k in binding}, binding)


@dataclass(frozen=True)
class CheckpointBinding:
    """A checkpoint bound to the env it is evaluated on.

    Attributes:
        directory: the training folder (absolute).
        manifest: its training manifest.
        label: the results label (``checkpoint.results_label``: profile, variant, seed; ``trained_<env>``
            when scored on another env; ``-step<S>`` for a snapshot).
        snapshot: S when the model is the folder's snapshot at S env steps (``snapshots/model-<S>.zip``).
    """

    directory: Path
    manifest: dict
    label: str
    snapshot: int | None = None

    @property
    def model_path(self) -> Path:
        """The model this binding loads: the folder (its final model.zip) or the snapshot file."""
        return self.directory if self.snapshot is None else snapshot_path(self.directory, self.snapshot)

    def planner_config(self, config: dict) -> dict:
        """``config`` (evaluation options) with ``checkpoint`` set to this folder (or its snapshot)."""
        return {**config, "checkpoint": str(self.model_path)}

    def variant(self, eval_label: str | None = None) -> str:
        """The results folder's variant: the label, then ``-<eval_label>`` when one is given (an
        evaluation mode such as ``stoch-feasible``)."""
        return f"{self.label}-{eval_label}" if eval_label else self.label

    @property
    def boundary(self) -> str:
        """The boundary rule the model was trained under (``env_rules.trained_boundary``)."""
        return trained_boundary(self.manifest)

    def evaluation_env(self, env: EnvSpec, explicit: bool = False) -> EnvSpec:
        """``env`` under the boundary rule this model was trained with: no planner is scored under a
        rule it was not trained with (``env_rules``).  An env left at the suite's rule takes the
        training's; an env that asks for another rule explicitly (``--env-set boundary=...``, then
        ``explicit``; the suite's own rule too) is refused.

        Raises:
            CheckpointError: ``env.boundary`` is not the training's rule and was asked for (``explicit``
                or not the suite's default).
        """
        trained = self.boundary
        if env.boundary == trained:
            return env
        if explicit or env.boundary != "suite":
            raise CheckpointError(f"{self.directory} was trained under the {trained!r} boundary rule; scoring it "
                                  f"under {env.boundary!r} is refused (drop --env-set boundary={env.boundary}, or "
                                  f"train a model under that rule)")
        return env.replace(boundary=trained)

    def results_dir(self, out_dir: str | Path, env_name: str, planner_name: str, eval_label: str | None = None) -> Path:
        return records.run_dir(out_dir, env_name, planner_name, self.variant(eval_label))


def resume_command(manifest: dict) -> str:
    """The ``ste-bench train`` command that resumes the training of ``manifest``."""
    variant = manifest.get("variant", "default")
    return (f"ste-bench train --agent {manifest.get('agent')} --env {(manifest.get('env') or {}).get('name')} "
            f"--profile {(manifest.get('profile') or {}).get('name')} --seed {manifest.get('seed', 0)}"
            + ("" if variant == "default" else f" --variant {variant}"))


#: Spec fields the whole-spec check leaves out: the boundary rule (``CheckpointBinding.evaluation_env``
#: has its own rule) and the description (text only).
_NOT_COMPARED = ("boundary", "description")


def trained_env_difference(manifest: dict, eval_env: EnvSpec, explicit: frozenset[str] = frozenset()) -> str | None:
    """The first field where the env a checkpoint trained on differs from the one a training on
    ``eval_env`` would use (``training_env``: the profile's filter and steps, the agent's episode rules),
    as ``"field: trained <a>, here <b>"``; None when they agree.

    ``explicit``: fields the evaluation sets on purpose (``--env-set``, a sweep cell's ``env_set``: a
    mismatch level, a stop rule), not compared.  A field the training's manifest does not record (a
    manifest older than the field) is not compared; a model-mismatch field it omits is at its default.
    """
    from types import SimpleNamespace

    from ...envs import MODEL_FIELDS
    from ...registry import planner_class

    profile = manifest.get("profile") or {}
    trainer = planner_class(manifest["agent"])(variant=manifest.get("variant", "default"))
    steps = SimpleNamespace(n_particles=profile.get("n_particles", eval_env.n_particles),
                            max_steps=profile.get("max_steps", eval_env.max_steps))  # all training_env reads
    expected = training_env(trainer, eval_env, steps)
    here = provenance.jsonable(expected.to_dict())
    trained = (manifest.get("env") or {}).get("spec") or {}
    for key in sorted(set(here) | set(trained)):
        if key in _NOT_COMPARED or key in explicit:
            continue
        if key not in trained and key not in MODEL_FIELDS:
            continue
        a, b = trained.get(key, MODEL_FIELDS.get(key)), here.get(key, MODEL_FIELDS.get(key))
        if a != b:
            return f"{key}: trained {a!r}, here {b!r}"
    return None


def bind_checkpoint(checkpoint: str | Path, env_name: str, allow_other_env: bool = False,
                    allow_incomplete: bool = False, eval_env: EnvSpec | None = None,
                    explicit: frozenset[str] = frozenset()) -> CheckpointBinding:
    """Bind a training folder (its final model.zip, or one of its snapshots) to evaluation on ``env_name``.

    Only a complete training's final model is a checkpoint: an unfinished one (manifest status
    ``running``, ``interrupted`` or ``failed``) is refused with the command that resumes it, unless
    ``allow_incomplete`` (its label then says ``incomplete<env steps>``).  A snapshot is a fixed model
    whatever the training's status.

    With ``eval_env`` the whole spec is compared, not only the name (``trained_env_difference``; the
    fields in ``explicit`` left out): a model trained on another env of the same name (an edited env
    file, a ``[mismatch]`` table) is refused like another env's, and with ``allow_other_env`` its label
    says ``trained_<env>_<fingerprint>``.

    Raises:
        CheckpointError: no such folder, no model.zip, no manifest, an unfinished training without
            ``allow_incomplete``, or a model trained on another env without ``allow_other_env``.
    """
    directory = resolve_checkpoint(checkpoint)
    manifest = read_manifest(directory)
    if manifest is None:
        raise CheckpointError(f"{directory} has no manifest.json; it was not written by `ste-bench train`")
    label = results_label(manifest, env_name, allow_other_env=allow_other_env)  # refuses another env's
    trained = (manifest.get("env") or {})
    if eval_env is not None and trained.get("name") == env_name:
        where = trained_env_difference(manifest, eval_env, explicit)
        if where is not None:
            if not allow_other_env:
                raise CheckpointError(f"{directory} was trained on another {env_name} than this one ({where}): "
                                      f"evaluate it on the env it trained on, or pass --allow-other-env (its "
                                      f"results label then says trained_{env_name}_{trained.get('fingerprint')})")
            label = f"{label}-trained_{env_name}_{trained.get('fingerprint')}"
    snapshot = snapshot_steps_of(checkpoint)
    status = manifest.get("status")
    if snapshot is None and status != "complete":
        budget = (manifest.get("profile") or {}).get("total_steps")
        if not allow_incomplete:
            raise CheckpointError(f"{directory} is an unfinished training (status {status!r}, "
                                  f"{manifest.get('env_steps')} of {budget} env steps): resume it with "
                                  f"`{resume_command(manifest)}`, score one of its snapshots "
                                  "(snapshots/model-<S>.zip), or pass --allow-incomplete (its results label then "
                                  "says incomplete)")
        label = f"{label}-incomplete{manifest.get('env_steps')}"
    if snapshot is not None:
        if str(snapshot) not in (manifest.get(SNAPSHOTS_KEY) or {}):
            raise CheckpointError(f"{checkpoint} is not a snapshot the manifest of {directory} records; point at "
                                  "one it records (its \"snapshots\"), or at the folder for its final model")
        label = f"{label}-step{snapshot}"
    return CheckpointBinding(directory.resolve(), manifest, label, snapshot)


__all__ = ["CheckpointBinding", "bind_checkpoint", "resume_command", "training_binding", "training_dir",
           "training_env"]
