"""Training curves from ``train_log.csv`` files: the data of the paper's Fig. 5 (success rate over
training) and Fig. 7 (the curiosity auxiliary reward over training).

Pure functions over the per-episode log (``agents/common/training.LOG_COLUMNS``); no torch.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd


def load_training_log(path: str | Path) -> pd.DataFrame:
    """A training log (a ``train_log.csv`` or the training folder holding one) as a DataFrame."""
    p = Path(path)
    if p.is_dir():
        p = p / "train_log.csv"
    if not p.is_file():
        raise ValueError(f"{p} does not exist; point at a training folder written by `ste-bench train`")
    df = pd.read_csv(p)
    missing = {"episode", "env_steps", "success", "return_e", "r_a_mean"} - set(df.columns)
    if missing:
        raise ValueError(f"{p} is not a ste-bench training log (missing {', '.join(sorted(missing))})")
    return df


def rolling_curves(log: pd.DataFrame, window: int = 100) -> pd.DataFrame:
    """Per-episode rolling means over the last ``window`` episodes (fewer at the start).

    Returns columns: episode, env_steps, success_rate (0-1, training criterion: converged within the
    training radius), return_e (extrinsic return), r_a (mean auxiliary reward of the episode's
    batches; NaN before learning starts), length (steps).
    """
    if window < 1:
        raise ValueError(f"window={window} must be >= 1")
    roll = lambda s: s.rolling(window, min_periods=1).mean()  # noqa: E731
    return pd.DataFrame({
        "episode": log["episode"].to_numpy(),
        "env_steps": log["env_steps"].to_numpy(),
        "success_rate": roll(log["success"].astype(float)).to_numpy(),
        "return_e": roll(log["return_e"].astype(float)).to_numpy(),
        "r_a": roll(log["r_a_mean"].astype(float)).to_numpy(),
        "length": roll(log["length"].astype(float)).to_numpy(),
    })


def plot_training_curves(logs: dict[str, pd.DataFrame], out: str | Path, window: int = 100) -> Path:
    """Success rate, extrinsic return and auxiliary reward against env steps, one line per label;
    writes a PNG to ``out`` and returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for label, log in logs.items():
        c = rolling_curves(log, window)
        axes[0].plot(c["env_steps"], 100 * c["success_rate"], label=label)
        axes[1].plot(c["env_steps"], c["return_e"], label=label)
        if np.isfinite(c["r_a"]).any():
            axes[2].plot(c["env_steps"], c["r_a"], label=label)
    for ax, title in zip(axes, (f"training SR, % (rolling {window} episodes)", "extrinsic return",
                                "auxiliary reward r_a (L_fwd)"), strict=True):
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("env steps")
        ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 0))
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
