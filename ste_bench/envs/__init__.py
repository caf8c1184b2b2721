"""Environment presets as versioned data: ``env1``, ``env2`` (Table I of the paper) and ``real_a``,
``real_b`` (simulated twins of the 8 m x 8 m real-world layouts of Sec. VI).

Each preset is a TOML file next to this module; ``load_env`` turns one into an ``EnvSpec``.  ``"2"``
and ``"env2"`` name the same preset (the CLI's ``--env 2``).  A path to a TOML file of the same shape
loads a custom environment.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path

CONVERGENCE_METRICS = ("position_std_m", "normalised_std")


def _pair(table: dict, key: str, where: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in table[key])
    except (KeyError, TypeError, ValueError):
        raise ValueError(f"{where}: `{key}` must be a [low, high] pair of numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ValueError(f"{where}: `{key}` = [{lo}, {hi}] must be finite with low <= high")
    return lo, hi


@dataclass(frozen=True)
class EnvSpec:
    """One environment: area, episode rules, scenario sampling ranges, sensor noise and filter settings.

    Units: metres, seconds, mg/s (env1/env2) or ppm-equivalent release units (real_a/real_b).
    ``start`` / ``source`` are fixed (x, y) positions or None for uniform over the area.
    """

    name: str
    version: int
    description: str
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    step_length: float
    max_steps: int
    success_radius: float
    train_success_radius: float
    start: tuple[float, float] | None
    source: tuple[float, float] | None
    q_range: tuple[float, float]
    tau_range: tuple[float, float]
    D_range: tuple[float, float]
    V_range: tuple[float, float]
    chi_deg_range: tuple[float, float]
    sigma_env: float
    beta: float
    n_particles: int
    q_prior: tuple[float, float]
    convergence_metric: str
    convergence_threshold: float

    def __post_init__(self) -> None:
        w = f"env {self.name!r}"
        if self.x_range[1] <= self.x_range[0] or self.y_range[1] <= self.y_range[0]:
            raise ValueError(f"{w}: the area must have positive width and height")
        if not self.step_length > 0:
            raise ValueError(f"{w}: step_length must be > 0 m")
        if self.max_steps < 1:
            raise ValueError(f"{w}: max_steps must be >= 1")
        if not (self.success_radius > 0 and self.train_success_radius > 0):
            raise ValueError(f"{w}: success radii must be > 0 m")
        if self.D_range[0] <= 0 or self.tau_range[0] <= 0:
            raise ValueError(f"{w}: D and tau ranges must be > 0 (diffusivity and lifetime are positive)")
        if self.V_range[0] < 0 or self.q_range[0] < 0 or self.q_prior[0] < 0:
            raise ValueError(f"{w}: V, q and the q prior must be >= 0")
        if not self.q_prior[1] > self.q_prior[0]:
            raise ValueError(f"{w}: q_prior must have high > low")
        if not (self.sigma_env > 0 and self.beta >= 0):
            raise ValueError(f"{w}: sigma_env must be > 0 and beta >= 0")
        if self.n_particles < 2:
            raise ValueError(f"{w}: n_particles must be >= 2")
        if self.convergence_metric not in CONVERGENCE_METRICS:
            raise ValueError(f"{w}: convergence_metric must be one of {CONVERGENCE_METRICS}")
        if not self.convergence_threshold > 0:
            raise ValueError(f"{w}: convergence_threshold must be > 0")
        for label, pos in (("start", self.start), ("source", self.source)):
            if pos is not None and not self.contains(*pos):
                raise ValueError(f"{w}: the fixed {label} position {pos} lies outside the area")

    @property
    def area(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) in m."""
        return (*self.x_range, *self.y_range)

    def contains(self, x: float, y: float) -> bool:
        """True when (x, y) lies inside the closed search area."""
        return self.x_range[0] <= x <= self.x_range[1] and self.y_range[0] <= y <= self.y_range[1]

    def to_dict(self) -> dict:
        return asdict(self)

    def fingerprint(self) -> str:
        """sha256 of the resolved spec: results made under another spec are refused on resume."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()[:16]

    def replace(self, **changes) -> EnvSpec:
        """A copy with some fields changed (validated again)."""
        return EnvSpec(**{**self.to_dict(), **changes})


PRESETS = ("env1", "env2", "real_a", "real_b")
_ALIASES = {"1": "env1", "2": "env2", "a": "real_a", "b": "real_b"}


def resolve_env_name(name: str) -> str:
    """Map the CLI's short names ("2", "env2", "real_a", "a") to a preset name."""
    key = str(name).strip().lower()
    key = _ALIASES.get(key, key)
    if key not in PRESETS:
        raise ValueError(f"unknown env {name!r}: choose one of {', '.join(PRESETS)} (or 1, 2), or a .toml path")
    return key


def env_from_toml_text(text: str, where: str) -> EnvSpec:
    """Parse one preset's TOML text into a validated ``EnvSpec``."""
    try:
        data = tomllib.loads(text)
        area, ep, ranges = data["area"], data["episode"], data["ranges"]
        sensor, filt = data["sensor"], data["filter"]
        start = data.get("start", {}).get("position")
        source = data.get("source", {}).get("position")
        return EnvSpec(
            name=str(data["name"]),
            version=int(data["version"]),
            description=str(data.get("description", "")),
            x_range=_pair(area, "x", where),
            y_range=_pair(area, "y", where),
            step_length=float(ep["step_length"]),
            max_steps=int(ep["max_steps"]),
            success_radius=float(ep["success_radius"]),
            train_success_radius=float(ep.get("train_success_radius", ep["success_radius"])),
            start=None if start is None else (float(start[0]), float(start[1])),
            source=None if source is None else (float(source[0]), float(source[1])),
            q_range=_pair(ranges, "q", where),
            tau_range=_pair(ranges, "tau", where),
            D_range=_pair(ranges, "D", where),
            V_range=_pair(ranges, "V", where),
            chi_deg_range=_pair(ranges, "chi_deg", where),
            sigma_env=float(sensor["sigma_env"]),
            beta=float(sensor["beta"]),
            n_particles=int(filt["n_particles"]),
            q_prior=_pair(filt, "q_prior", where),
            convergence_metric=str(filt["convergence_metric"]),
            convergence_threshold=float(filt["convergence_threshold"]),
        )
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{where}: not valid TOML ({err})") from None
    except KeyError as err:
        raise ValueError(f"{where}: missing key {err} (compare with ste_bench/envs/env1.toml)") from None


def load_env(name_or_path: str | Path) -> EnvSpec:
    """Load a preset by name ("env2", "2", "real_a") or a custom environment from a .toml path."""
    text_name = str(name_or_path)
    if text_name.endswith(".toml"):
        path = Path(text_name)
        if not path.is_file():
            raise ValueError(f"env file {path} does not exist")
        return env_from_toml_text(path.read_text(), str(path))
    preset = resolve_env_name(text_name)
    text = resources.files(__name__).joinpath(f"{preset}.toml").read_text()
    return env_from_toml_text(text, f"preset {preset}")
