"""Validation curves (``ste-bench curve``): a training's snapshots and final model, each scored on
validation scenarios.

The points of a training folder's curve are its snapshots (``snapshots/model-<S>.zip``, the env steps of
``profiles.snapshot_steps``, as its manifest records them) and, once the training is complete, its final
model at the profile's budget.  Each point is scored greedily in the card's evaluation mode (the default
evaluation config: deterministic, masked where the config masks) on the first ``VALIDATION_EPISODES``
scenarios of the eval branch's seed ``VALIDATION_SEED`` draw (never the frozen set, which is for the
reported numbers), through the runner, so a stopped scoring resumes and finished points write nothing:

    <training folder>/curve/<env>/<agent>__step<S>/   episodes.csv + manifest.json of the point at S
    <training folder>/curve.csv                       one row per point (``CURVE_COLUMNS``)

``best`` marks the point with the highest validation SR (ties: the later point): the "best on
validation" model, scored on the frozen set as a labelled second reading beside the final model.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from . import provenance
from .agents.common.checkpoint import SNAPSHOTS_KEY as _SNAPSHOTS
from .agents.common.checkpoint import CheckpointError, read_manifest, resolve_checkpoint, snapshot_path
from .report.learning_curves import CURVE_COLUMNS, CURVE_CSV, CURVE_DIR, VALIDATION_EPISODES, VALIDATION_SEED


def curve_points(directory: Path, manifest: dict) -> list[tuple[int, Path, bool]]:
    """(env steps, model path, is final) of every point of the folder's curve, by env steps: the
    snapshots its manifest records, then the final model when the training is complete."""
    points = [(int(s), snapshot_path(directory, int(s)), False) for s in (manifest.get(_SNAPSHOTS) or {})]
    if manifest.get("status") == "complete":
        points.append((int(manifest["env_steps"]), directory, True))
    return sorted(points, key=lambda p: p[0])


def score_curve(training_dir: str | Path, episodes: int = VALIDATION_EPISODES, seed: int = VALIDATION_SEED,
                workers: int = 1, progress: bool = False, backend: str = "local") -> pd.DataFrame:
    """Score every point of a training folder's curve (module docstring); write and return curve.csv.

    Raises:
        CheckpointError: not a training folder, or one with no point to score yet.
        ValueError: bad ``episodes`` / ``workers`` (before anything runs).
    """
    from .agents.common.binding import bind_checkpoint
    from .envs import load_env
    from .report.metrics import mean_travel_distance, success_rate
    from .runner.evaluate import evaluate
    from .runner.records import load_results
    from .sim.scenario import eval_scenarios

    if episodes < 1 or workers < 1:
        raise ValueError(f"episodes={episodes} and workers={workers} must be >= 1")
    directory = resolve_checkpoint(training_dir) if Path(training_dir).is_file() else Path(training_dir)
    manifest = read_manifest(directory)
    if manifest is None:
        raise CheckpointError(f"{directory} has no manifest.json; point at a training folder of `ste-bench train`")
    points = curve_points(directory, manifest)
    if not points:
        raise CheckpointError(f"{directory} has no snapshot yet and is not complete: nothing to score")
    env = load_env(manifest["env"]["name"])
    scenarios = eval_scenarios(env, episodes, seed)
    ids = {s.scenario_id for s in scenarios}
    rows = []
    for steps, model, final in points:
        binding = bind_checkpoint(model, env.name, eval_env=env)
        result = evaluate(manifest["agent"], binding.planner_config({}), binding.evaluation_env(env), scenarios,
                          workers, directory / CURVE_DIR, variant=f"step{steps}", progress=progress,
                          scenario_source={"kind": "seed", "seed": seed}, backend=backend)
        df = load_results(result.run_dir)
        df = df[df["scenario_id"].isin(ids)]
        sr = success_rate(df["success"].to_numpy())
        mtd = mean_travel_distance(df["distance_m"].to_numpy(), df["success"].to_numpy())
        rows.append({"env_steps": steps, "final": final, "episodes": len(df), "successes": int(df["success"].sum()),
                     "sr": sr.value, "sr_lo": sr.lo, "sr_hi": sr.hi, "mtd_m": mtd.value, "best": False,
                     "model": str(Path(model).relative_to(directory)) if Path(model) != directory else "model.zip"})
    curve = pd.DataFrame(rows, columns=CURVE_COLUMNS)
    best = max(range(len(curve)), key=lambda i: (curve["sr"].iloc[i], curve["env_steps"].iloc[i]))
    curve.loc[best, "best"] = True
    provenance.write_text_atomic(directory / CURVE_CSV, curve.to_csv(index=False, float_format="%.6g"))
    return curve


def best_on_validation(curve: pd.DataFrame) -> pd.Series:
    """The curve's ``best`` row."""
    return curve[curve["best"]].iloc[0]


__all__ = ["CURVE_COLUMNS", "CURVE_CSV", "CURVE_DIR", "VALIDATION_EPISODES", "VALIDATION_SEED", "best_on_validation",
           "curve_points", "score_curve"]
