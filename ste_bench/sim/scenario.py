"""Scenario sampling from one SeedSequence tree, with train and eval branches kept apart, and the frozen
held-out eval sets (1,000 scenarios per env) that every planner is scored on.

Seed tree (all keys are fixed integers, so the tree is the same on every machine):

    SeedSequence(ROOT_ENTROPY, spawn_key=(branch, env_key, seed, index))
        branch  = TRAIN (0) or EVAL (1)
        env_key = crc32 of the env name
        seed    = the draw's seed: the frozen eval sets are EVAL with seed FROZEN_EVAL_SEED (0);
                  ``--seed S`` draws from the EVAL branch with seed S instead
        index   = scenario index within the draw

Each scenario's ``episode_seed`` seeds everything random inside its episode (sensor noise, filter,
planner), so an episode depends on nothing but its scenario row: the same result on any worker.
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
import zlib
from dataclasses import astuple, dataclass, fields
from importlib import resources

import numpy as np

from ..envs import EnvSpec
from .plume import PlumeParams

ROOT_ENTROPY = 0x5_7E_BE_4C_2026  # fixed root of the project's seed tree
TRAIN, EVAL = 0, 1
FROZEN_EVAL_SEED = 0
FROZEN_EVAL_SIZE = 1000


@dataclass(frozen=True)
class Scenario:
    """One episode's ground truth.

    Attributes:
        scenario_id: index within its draw.
        xs, ys: source position, m.  q: release rate (mg/s for env1/env2).
        D (m^2/s), tau (s), V (m/s), chi (rad): plume parameters.
        start_x, start_y: agent start, m.
        episode_seed: 63-bit seed of the episode's noise, filter and planner streams.
    """

    scenario_id: int
    xs: float
    ys: float
    q: float
    D: float
    tau: float
    V: float
    chi: float
    start_x: float
    start_y: float
    episode_seed: int

    @property
    def plume(self) -> PlumeParams:
        return PlumeParams(D=self.D, tau=self.tau, V=self.V, chi=self.chi)

    def episode_rngs(self) -> tuple[np.random.Generator, np.random.Generator, np.random.Generator]:
        """Independent (noise, filter, planner) generators for this scenario's episode."""
        children = np.random.SeedSequence(self.episode_seed).spawn(3)
        return tuple(np.random.default_rng(c) for c in children)  # type: ignore[return-value]


COLUMNS = tuple(f.name for f in fields(Scenario))


def _env_key(env_name: str) -> int:
    return zlib.crc32(env_name.encode())


def _sample_one(env: EnvSpec, seq: np.random.SeedSequence, scenario_id: int) -> Scenario:
    rng = np.random.default_rng(seq)
    x0, x1, y0, y1 = env.area
    if env.source is None:
        xs, ys = rng.uniform(x0, x1), rng.uniform(y0, y1)
    else:
        xs, ys = env.source
    if env.start is None:
        sx, sy = rng.uniform(x0, x1), rng.uniform(y0, y1)
    else:
        sx, sy = env.start
    q = rng.uniform(*env.q_range)
    tau = rng.uniform(*env.tau_range)
    D = rng.uniform(*env.D_range)
    V = rng.uniform(*env.V_range)
    chi = math.radians(rng.uniform(*env.chi_deg_range))
    episode_seed = int(rng.integers(0, 2**63 - 1))
    return Scenario(scenario_id, float(xs), float(ys), float(q), float(D), float(tau), float(V), chi,
                    float(sx), float(sy), episode_seed)


#: The most scenarios one draw (one run, one audit) may hold: each is a Python object of ~1 kB, and a run
#: keeps its draw in memory, so a mistyped count would otherwise grow until the machine runs out.
MAX_EPISODES = 1_000_000


def check_episode_count(n: int, option: str = "--episodes") -> int:
    """``n`` when 1 <= n <= ``MAX_EPISODES``; else ValueError naming ``option`` and the bound."""
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_EPISODES:
        raise ValueError(f"{option} {n!r} must be an integer from 1 to {MAX_EPISODES:,} (one draw; split a larger "
                         "evaluation into runs over other --seed draws)")
    return n


def sample_scenarios(env: EnvSpec, n: int, seed: int = FROZEN_EVAL_SEED, branch: int = EVAL,
                     start: int = 0) -> list[Scenario]:
    """Draw scenarios ``start .. start+n-1`` of (branch, env, seed).  Each depends only on its index
    (at most ``MAX_EPISODES`` per draw)."""
    if n < 0 or start < 0:
        raise ValueError("n and start must be >= 0")
    if n > MAX_EPISODES:
        raise ValueError(f"{n:,} scenarios in one draw: at most {MAX_EPISODES:,}")
    if branch not in (TRAIN, EVAL):
        raise ValueError("branch must be TRAIN (0) or EVAL (1)")
    if seed < 0:
        raise ValueError(f"seed {seed} must be >= 0")
    key = (branch, _env_key(env.name), seed)
    return [
        _sample_one(env, np.random.SeedSequence(ROOT_ENTROPY, spawn_key=(*key, i)), i)
        for i in range(start, start + n)
    ]


def train_scenarios(env: EnvSpec, n: int, seed: int = 0, start: int = 0) -> list[Scenario]:
    """Training scenarios: the TRAIN branch, disjoint from every eval draw by construction."""
    return sample_scenarios(env, n, seed=seed, branch=TRAIN, start=start)


# ----------------------------------------------------------------------------- frozen eval sets

def scenarios_to_csv(scenarios: list[Scenario]) -> str:
    """CSV text (floats in repr, so they round-trip exactly)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for s in scenarios:
        w.writerow([repr(v) if isinstance(v, float) else str(v) for v in astuple(s)])
    return buf.getvalue()


def scenarios_from_csv(text: str, where: str = "scenario file") -> list[Scenario]:
    rows = list(csv.reader(io.StringIO(text)))
    if not rows or tuple(rows[0]) != COLUMNS:
        raise ValueError(f"{where}: header must be {','.join(COLUMNS)}")
    out = []
    for n, row in enumerate(rows[1:], start=2):
        if len(row) != len(COLUMNS):
            raise ValueError(f"{where}: line {n} has {len(row)} fields, expected {len(COLUMNS)}")
        vals = [int(row[0]), *(float(v) for v in row[1:-1]), int(row[-1])]
        out.append(Scenario(*vals))
    return out


def frozen_file_name(env_name: str) -> str:
    return f"{env_name}_eval.csv"


def _data_dir():
    return resources.files("ste_bench.data").joinpath("scenarios")


def frozen_checksums() -> dict[str, str]:
    """file name -> sha256 from the package's SHA256SUMS."""
    text = _data_dir().joinpath("SHA256SUMS").read_text()
    out = {}
    for line in text.splitlines():
        if line.strip():
            digest, name = line.split()
            out[name] = digest
    return out


def frozen_eval_scenarios(env: EnvSpec) -> list[Scenario]:
    """The frozen 1,000 eval scenarios of a preset env, verified against their sha256."""
    name = frozen_file_name(env.name)
    path = _data_dir().joinpath(name)
    if not path.is_file():
        raise ValueError(f"env {env.name!r} has no frozen eval set; pass --seed S to draw scenarios")
    data = path.read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    expected = frozen_checksums().get(name)
    if digest != expected:
        raise ValueError(f"{name} does not match its sha256 in SHA256SUMS: reinstall ste-bench "
                         "(never edit a frozen eval set; draw a new one with --seed S)")
    return scenarios_from_csv(data.decode(), name)


def eval_scenarios(env: EnvSpec, episodes: int, seed: int | None = None,
                   draw_hint: str = "--seed S") -> list[Scenario]:
    """What an evaluation scores: the first ``episodes`` frozen eval scenarios of ``env`` or, with ``seed``,
    scenarios 0 .. episodes-1 of that seed's eval-branch draw (validation scenarios).  One rule for
    ``ste-bench run`` and the sweep's cells.

    Raises:
        ValueError: more episodes than the frozen set holds (the message names ``draw_hint``, the way
            the caller's user asks for a seeded draw), or an env without a frozen set.
    """
    if seed is not None:
        return sample_scenarios(env, episodes, seed=seed)
    scenarios = frozen_eval_scenarios(env)
    if episodes > len(scenarios):
        raise ValueError(f"{episodes} episodes exceed the {len(scenarios)} frozen eval scenarios of {env.name}; "
                         f"ask for at most {len(scenarios)} or use {draw_hint} to draw validation scenarios")
    return scenarios[:episodes]


def write_frozen_sets(directory, envs: list[EnvSpec]) -> None:
    """(Maintainers only) regenerate the frozen CSVs and SHA256SUMS.  Changing them changes every result."""
    from pathlib import Path

    d = Path(directory)
    sums = []
    for env in envs:
        text = scenarios_to_csv(sample_scenarios(env, FROZEN_EVAL_SIZE, seed=FROZEN_EVAL_SEED))
        (d / frozen_file_name(env.name)).write_text(text)
        sums.append(f"{hashlib.sha256(text.encode()).hexdigest()}  {frozen_file_name(env.name)}")
    (d / "SHA256SUMS").write_text("\n".join(sums) + "\n")
