"""The episode rules a learned planner trains under, where they differ from the env preset's.

A public code's own training rules (Park's MVG-RDDPG env, Shi's AGDC env) differ from the suite's in
the boundary rule, the convergence test and the success radius.  ``EnvRules`` names those changes as
a nested field (``env_rules``) of an agent's config, so a variant can set them (``park_env``,
``shi_env``) and a training folder's manifest records them twice: in its agent config and in its
training env spec (``training_env_spec``).

What each rule changes:

* ``boundary`` is the one rule of both training and evaluation: a checkpoint trained under "clip" is
  scored under "clip" (``binding.CheckpointBinding.evaluation_env``, from the training manifest's env
  spec: ``trained_boundary``), so no planner is scored under a boundary rule it was not trained with.
* ``convergence_metric``, ``convergence_threshold`` and ``train_success_radius`` change the training
  env's end of an episode and its goal test only.  Evaluation keeps the env preset's stop rule and
  success radius, the same for every row of a table.

The empty values ("" and 0.0) keep the preset's rule.  Every learned planner's default config sets
``boundary = "clip"`` (the training protocol's one rule, docs/design.md section 4) and records ``env_rules`` in its
manifests; a manifest written before has no ``env_rules`` and rebuilds ``EnvRules()``, the preset's
"suite" rule it was trained under (the field's ``when_absent``, ``ste_bench/config_records.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ...envs import EnvSpec


@dataclass(frozen=True)
class EnvRules:
    """Changes to the env preset's episode rules in training (module docstring).

    Attributes:
        boundary: "" (the preset's: "suite") or one of ``envs.BOUNDARY_RULES`` ("suite", "clip");
            applies to training and evaluation alike ("clip" in every learned default config).
        convergence_metric: "" (the preset's) or one of ``envs.CONVERGENCE_METRICS``; training only.
        convergence_threshold: 0 (the preset's) or the training env's convergence threshold (> 0, in the
            metric's units); training only.
        train_success_radius: 0 (the preset's) or the training env's success radius (m, > 0): the goal
            test of a converged or stopped training episode; training only.
    """

    boundary: str = ""
    convergence_metric: str = ""
    convergence_threshold: float = 0.0
    train_success_radius: float = 0.0

    def __post_init__(self) -> None:
        from ...envs import BOUNDARY_RULES, CONVERGENCE_METRICS

        if self.boundary not in ("", *BOUNDARY_RULES):
            raise ValueError(f"env_rules.boundary={self.boundary!r}: choose one of {', '.join(BOUNDARY_RULES)} "
                             "(or leave it empty for the env's rule)")
        if self.convergence_metric not in ("", *CONVERGENCE_METRICS):
            raise ValueError(f"env_rules.convergence_metric={self.convergence_metric!r}: choose one of "
                             f"{', '.join(CONVERGENCE_METRICS)} (or leave it empty for the env's rule)")
        for name in ("convergence_threshold", "train_success_radius"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
                    and value >= 0):
                raise ValueError(f"env_rules.{name}={value!r} must be a finite number >= 0 (0: the env's)")

    def training_env_spec(self, env: EnvSpec) -> EnvSpec:
        """``env`` with these rules applied: the training env's spec."""
        changes = {"boundary": self.boundary, "convergence_metric": self.convergence_metric,
                   "convergence_threshold": self.convergence_threshold,
                   "train_success_radius": self.train_success_radius}
        changes = {k: v for k, v in changes.items() if v not in ("", 0.0)}
        return env.replace(**changes) if changes else env


def trained_boundary(manifest: dict) -> str:
    """The boundary rule a training folder's manifest says its model was trained under ("suite" when
    its training env spec has none: every folder made before the rule existed)."""
    spec = ((manifest.get("env") or {}).get("spec") or {}) if isinstance(manifest, dict) else {}
    return str(spec.get("boundary", "suite"))


__all__ = ["EnvRules", "trained_boundary"]
