"""Synthetic results folders of a learned planner for the table tests: the rows and the manifest that
``ste-bench run --checkpoint`` writes, with made-up successes and only the fields the tables read."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ste_bench.runner.rows import HEADER_LINE, format_row


def learned_folder(root: Path, env: str, planner: str, seed: int, success: np.ndarray,
                   variant: str = "default") -> Path:
    """``root/<env>/<planner>__[<variant>-]short[-seed<S>]``: one row per scenario id 0..n-1 (success
    ``success[id]``: converged in 50 steps within 0.5 m, else the 300-step limit at 5 m) of a model of
    ``planner`` trained as ``variant`` with seed ``seed`` at the ``short`` profile."""
    label = ("short" if variant == "default" else f"{variant}-short") + (f"-seed{seed}" if seed else "")
    d = root / env / f"{planner}__{label}"
    d.mkdir(parents=True)
    rows = [HEADER_LINE]
    for sid, ok in enumerate(success):
        steps = 50 if ok else 300
        rows.append(format_row({
            "planner": planner, "env": env, "env_version": 1, "variant": label, "scenario_id": sid,
            "episode_seed": 1000 + sid, "success": bool(ok), "converged": bool(ok), "error_m": 0.5 if ok else 5.0,
            "est_x": 10.0, "est_y": 20.0, "steps": steps, "distance_m": 2.0 * steps,
            "reason": "converged" if ok else "max_steps", "final_stat": 0.05 if ok else 3.0, "n_resamples": 0,
            "n_decisions": steps, "decision_time_mean_s": 1e-3, "decision_time_p95_s": 2e-3,
            "decision_time_max_s": 3e-3, "wall_time_s": 0.1,
        }))
    (d / "episodes.csv").write_text("".join(rows), encoding="utf-8")
    manifest = {
        "config": {
            "env": {"spec": {"name": env, "convergence_metric": "position_std_m", "convergence_threshold": 0.1}},
            "planner": {"name": planner, "class": f"fixture:{planner}",
                        "config": {"agent_config": {}, "variant": variant,
                                   "checkpoint": {"env": env, "profile": "short", "seed": seed}}},
            "variant": label, "scenarios": {"kind": "frozen"}, "schema": 1,
        },
        "runs": [{"status": "complete", "git_commit": "0" * 40, "n_requested": len(success),
                  "n_new": len(success)}],
    }
    (d / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    return d
