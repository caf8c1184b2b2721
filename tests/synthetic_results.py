"""Synthetic results folders for the table tests: the rows and the manifest that ``ste-bench run``
writes (``--checkpoint`` for a learned planner), with made-up successes and only the fields the tables
read."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ste_bench.runner.rows import HEADER_LINE, format_row

#: The paper's numbers the tables print beside ours.
PAPER_NUMBERS = Path(__file__).resolve().parent.parent / "paper_tables" / "paper_numbers.toml"


def first_successes(sr: float, n: int = 200) -> np.ndarray:
    """(n,) bools: the first round(sr * n) scenario ids succeed, the rest fail."""
    s = np.zeros(n, dtype=bool)
    s[: round(sr * n)] = True
    return s


def _rows(planner: str, env: str, label: str, success: np.ndarray, steps_ok) -> str:
    rows = [HEADER_LINE]
    for sid, ok in enumerate(success):
        steps = int(np.broadcast_to(steps_ok, success.shape)[sid]) if ok else 300
        rows.append(format_row({
            "planner": planner, "env": env, "env_version": 1, "variant": label, "scenario_id": sid,
            "episode_seed": 1000 + sid, "success": bool(ok), "converged": bool(ok), "error_m": 0.5 if ok else 5.0,
            "est_x": 10.0, "est_y": 20.0, "steps": steps, "distance_m": 2.0 * steps,
            "reason": "converged" if ok else "max_steps", "final_stat": 0.05 if ok else 3.0, "n_resamples": 0,
            "n_decisions": steps, "decision_time_mean_s": 1e-3, "decision_time_p95_s": 2e-3,
            "decision_time_max_s": 3e-3, "wall_time_s": 0.1,
        }))
    return "".join(rows)


def free_folder(root: Path, env: str, planner: str, success: np.ndarray, config: dict | None = None,
                variant: str = "default", steps_ok=50) -> Path:
    """``root/<env>/<planner>[__<variant>]`` of a training-free planner with planner config ``config``:
    one row per scenario id (success ``success[id]`` in ``steps_ok`` steps, a scalar or per id, within
    0.5 m; else the 300-step limit at 5 m)."""
    d = root / env / (planner if variant == "default" else f"{planner}__{variant}")
    d.mkdir(parents=True)
    (d / "episodes.csv").write_text(_rows(planner, env, variant, success, steps_ok), encoding="utf-8")
    manifest = {
        "config": {
            "env": {"spec": {"name": env, "convergence_metric": "position_std_m", "convergence_threshold": 0.1}},
            "planner": {"name": planner, "class": f"fixture:{planner}", "config": dict(config or {})},
            "variant": variant, "scenarios": {"kind": "frozen"}, "schema": 1,
        },
        "runs": [{"status": "complete", "git_commit": "0" * 40, "n_requested": len(success),
                  "n_new": len(success)}],
    }
    (d / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    return d


def learned_folder(root: Path, env: str, planner: str, seed: int, success: np.ndarray,
                   variant: str = "default", profile: str = "short") -> Path:
    """``root/<env>/<planner>__[<variant>-]short[-seed<S>]``: one row per scenario id 0..n-1 (success
    ``success[id]``: converged in 50 steps within 0.5 m, else the 300-step limit at 5 m) of a model of
    ``planner`` trained as ``variant`` with seed ``seed`` at ``profile`` (default ``short``)."""
    label = (profile if variant == "default" else f"{variant}-{profile}") + (f"-seed{seed}" if seed else "")
    d = root / env / f"{planner}__{label}"
    d.mkdir(parents=True)
    (d / "episodes.csv").write_text(_rows(planner, env, label, success, 50), encoding="utf-8")
    manifest = {
        "config": {
            "env": {"spec": {"name": env, "convergence_metric": "position_std_m", "convergence_threshold": 0.1}},
            "planner": {"name": planner, "class": f"fixture:{planner}",
                        "config": {"agent_config": {}, "variant": variant,
                                   "checkpoint": {"env": env, "profile": profile, "seed": seed}}},
            "variant": label, "scenarios": {"kind": "frozen"}, "schema": 1,
        },
        "runs": [{"status": "complete", "git_commit": "0" * 40, "n_requested": len(success),
                  "n_new": len(success)}],
    }
    (d / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    return d
