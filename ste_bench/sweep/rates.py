"""Measured rates behind a sweep's core-hour estimates: training env steps per second from the training
manifests on disk, evaluation seconds per episode from the results rows on disk (``DEFAULT_*`` when
none is there yet)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..runner import records
from .spec import Spec

#: Training rate when no training manifest is on disk: the measured CIG-RL rate on one core (docs/performance.md).
DEFAULT_TRAIN_STEPS_PER_S = 75.0
#: Core-seconds per evaluation episode when no results rows are on disk (Infotaxis env2 here: 0.24).
DEFAULT_EVAL_S_PER_EPISODE = 0.25


@dataclass
class Rates:
    """Measured rates found on disk (see the module docstring)."""

    train: list[dict] = field(default_factory=list)         # training manifests (agent, variant, profile, ...)
    eval_s: dict[tuple[str, str], tuple[float, int]] = field(default_factory=dict)  # (planner, env) -> (s/ep, n)

    def steps_per_s(self, agent: str, variant: str, profile: str) -> tuple[float, str]:
        tries = ((lambda m: m["agent"] == agent and m["variant"] == variant and m["profile"] == profile),
                 (lambda m: m["agent"] == agent and m["profile"] == profile),
                 (lambda m: m["agent"] == agent), (lambda m: True))
        for match in tries:
            found = [m["rate"] for m in self.train if match(m)]
            if found:
                return sum(found) / len(found), f"{len(found)} manifest(s)"
        return DEFAULT_TRAIN_STEPS_PER_S, "default"

    def episode_length(self, env: str, profile_max_steps: int) -> float:
        lengths = [m["steps_per_episode"] for m in self.train if m["env"] == env and m["steps_per_episode"]]
        return sum(lengths) / len(lengths) if lengths else float(profile_max_steps)

    def s_per_episode(self, planner: str, env: str) -> tuple[float, str]:
        if (planner, env) in self.eval_s:
            s, n = self.eval_s[(planner, env)]
            return s, f"{n} rows"
        return DEFAULT_EVAL_S_PER_EPISODE, "default"


def measure_rates(spec: Spec) -> Rates:
    """Training manifests under every ``TRAIN_OUT/train`` and results rows under every ``OUT`` of the spec."""
    import json

    rates = Rates()
    for root in sorted({Path(c.train_out) / "train" for c in spec.cells}):
        for path in sorted(root.glob("*/*/*/manifest.json")):
            try:
                m = json.loads(path.read_text())
                rate = float(m["env_steps_per_s"])
                episodes = int(m.get("episodes") or 0)
                rates.train.append({"agent": m["agent"], "variant": m.get("variant", "default"),
                                    "profile": m["profile"]["name"], "env": m["env"]["name"], "rate": rate,
                                    "steps_per_episode": (m["env_steps"] / episodes) if episodes else 0.0})
            except (OSError, ValueError, KeyError, TypeError):
                continue
    sums: dict[tuple[str, str], list[float]] = {}
    import pandas as pd

    for root in sorted({Path(c.out) for c in spec.cells}):
        if not root.is_dir():
            continue
        for csv_path in records.find_results(root):
            if "train" in csv_path.relative_to(root).parts[:1]:
                continue
            try:
                df = pd.read_csv(csv_path, usecols=["planner", "env", "wall_time_s"])
            except (OSError, ValueError):
                continue
            for (planner, env), g in df.groupby(["planner", "env"]):
                acc = sums.setdefault((str(planner), str(env)), [0.0, 0])
                vals = pd.to_numeric(g["wall_time_s"], errors="coerce").dropna()
                acc[0] += float(vals.sum())
                acc[1] += int(len(vals))
    rates.eval_s = {k: (s / n, n) for k, (s, n) in sums.items() if n}
    return rates
