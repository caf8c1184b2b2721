"""Environment presets as versioned data: ``env1``, ``env2`` (Table I of the paper) and ``real_a``,
``real_b`` (simulated twins of the 8 m x 8 m real-world layouts of Sec. VI).

Each preset is a TOML file next to this module; ``load_env`` turns one into an ``EnvSpec``.  ``"2"``
and ``"env2"`` name the same preset (the CLI's ``--env 2``).  A path to a TOML file of the same shape
loads a custom environment.

Validation happens in ``EnvSpec.__post_init__``, so every way in (a TOML file, ``--env-set``,
``EnvSpec.replace``) gets the same checks, and a bad value raises ``EnvSpecError`` (a ``ValueError``)
naming the field, the value and what is expected:

* integers (``version``, ``max_steps``, ``n_particles``) must be integers: ``2.5``, ``"2000"`` and also an
  integral float such as ``2000.0`` are refused (write ``2000``), and a boolean is not an integer;
* every other number must be a finite real number (an int is accepted and stored as a float; a string
  such as ``"0.4"`` or a boolean is refused);
* ranges are two finite numbers ``[low, high]`` with ``low <= high`` (``low < high`` for the area and
  the q prior), with the sign rules of each quantity (D, tau > 0; V, q >= 0);
* ``step_length``, the success radii, ``sigma_env`` and ``convergence_threshold`` are finite and > 0,
  ``beta`` finite and >= 0; ``convergence_metric`` is one of ``CONVERGENCE_METRICS``;
* ``start`` / ``source`` are None or a finite (x, y) pair inside the area;
* ``name`` is a safe path component (``ste_bench.names.check_name``): results go to ``OUT/<name>/...``;
* the model-mismatch fields (``MODEL_FIELDS``, ``sim/mismatch.py``): relative errors ``mismatch_D``,
  ``mismatch_tau`` > -1 and ``mismatch_V`` >= -1, at most ``MAX_RELATIVE_ERROR`` = 100 (below 1 in
  magnitude with ``mismatch_draw = "uniform"``), ``mismatch_chi_deg`` within [-180, 180], ``mismatch_draw``
  one of ``MISMATCH_DRAWS``,
  ``meander_std_deg`` within [0, 180] and ``meander_corr_steps`` > 0.

* ``boundary`` (``[episode] boundary``) one of ``BOUNDARY_RULES``: "suite" (default) or "clip".

The model-mismatch fields default to "no mismatch" (the filter knows the true plume, as in the paper)
and are left out of ``to_dict`` and so of the fingerprint and the manifest while they hold their
defaults: an env without mismatch is the env it always was, and its results folders stay its own.
So is ``boundary`` at "suite" (``RULE_FIELDS``).

A TOML file may hold only the known tables and keys (a typo is refused rather than ignored).
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path

from ..config_records import config_to_dict, recorded_field
from ..config_values import is_int, is_real
from ..names import check_name

CONVERGENCE_METRICS = ("position_std_m", "normalised_std")
#: The boundary rules (``EnvSpec.boundary``): what happens to a move that would leave the area.
#: "suite": evaluation ends the episode as a failure (``out_of_area``), training refuses the move with
#: the agent's penalty (``agents/common/env.py``); "clip": in training and evaluation alike the position
#: is clipped to the area's edge and the move counts (the rule of Park's and Shi's public envs).
BOUNDARY_RULES = ("suite", "clip")
#: Episode-rule fields added after results were committed (``EnvSpec``'s record rule leaves them out of
#: ``to_dict`` at their defaults, as the model-mismatch fields): name -> default, filled below the class.
RULE_FIELDS: dict[str, object] = {}
#: How the model errors apply per scenario (``sim/mismatch.py``): as given, or each drawn uniformly
#: from [-|e|, +|e|] on the scenario's own seed branch.
MISMATCH_DRAWS = ("fixed", "uniform")
#: The largest fixed relative model error (a factor of 101): far beyond any plausible model error, and
#: small enough that the assumed plume's arithmetic stays finite (1e300 would overflow it).
MAX_RELATIVE_ERROR = 100.0
#: The model-mismatch fields and their defaults (no mismatch; left out of ``to_dict`` at these values):
#: name -> default, filled from ``EnvSpec``'s fields below the class.
MODEL_FIELDS: dict[str, object] = {}


class EnvSpecError(ValueError):
    """A bad ``EnvSpec`` field.  ``field``, ``value`` and ``expected`` let a caller reword the message
    for where the value came from (a TOML key, an ``--env-set`` option)."""

    def __init__(self, env_name: str, field: str, value, expected: str):
        self.env_name, self.field, self.value, self.expected = env_name, field, value, expected
        super().__init__(f"env {env_name!r}: {field} = {describe_value(value)} {expected}")


def describe_value(value) -> str:
    """``repr`` of a config value, saying when it is a string or a boolean (``'0.4' (a string)``)."""
    if isinstance(value, str):
        return f"{value!r} (a string)"
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    return repr(value)


#: Integer fields and their minimum.
_INTS = {"version": 1, "max_steps": 1, "n_particles": 2}
#: Scalar float fields: (strictly positive?, unit for the message).
_FLOATS = {"step_length": (True, " m"), "success_radius": (True, " m"), "train_success_radius": (True, " m"),
           "sigma_env": (True, ""), "beta": (False, ""), "convergence_threshold": (True, "")}
#: Range fields: (lower-bound rule, strictly increasing?).  Rule: None, ">= 0" or "> 0".
_RANGES = {"x_range": (None, True), "y_range": (None, True), "q_range": (">= 0", False),
           "tau_range": ("> 0", False), "D_range": ("> 0", False), "V_range": (">= 0", False),
           "chi_deg_range": (None, False), "q_prior": (">= 0", True)}


def _check_range(env: str, field: str, v) -> tuple[float, float]:
    rule, strict = _RANGES[field]
    order = "low < high" if strict else "low <= high"
    expected = f"must be a [low, high] pair of finite numbers with {order}" + (f" and low {rule}" if rule else "")
    if not (isinstance(v, (list, tuple)) and len(v) == 2 and all(is_real(x) for x in v)):
        raise EnvSpecError(env, field, v, expected)
    lo, hi = float(v[0]), float(v[1])
    if not (math.isfinite(lo) and math.isfinite(hi)) or (hi <= lo if strict else hi < lo):
        raise EnvSpecError(env, field, v, expected)
    if (rule == "> 0" and not lo > 0) or (rule == ">= 0" and not lo >= 0):
        raise EnvSpecError(env, field, v, expected)
    return lo, hi


@dataclass(frozen=True)
class EnvSpec:
    """One environment: area, episode rules, scenario sampling ranges, sensor noise and filter settings.

    Units: metres, seconds, mg/s (env1/env2) or ppm-equivalent release units (real_a/real_b).
    ``start`` / ``source`` are fixed (x, y) positions or None for uniform over the area.  Construction
    validates and normalises every field (see the module docstring); a bad one raises ``EnvSpecError``.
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
    # Model mismatch (sim/mismatch.py): the plume the filter and the planners assume against the truth.
    # These and ``boundary`` were added after results were committed: left out of ``to_dict`` (so of the
    # fingerprint and the manifests) at their defaults (``config_records``).
    mismatch_D: float = recorded_field(0.0, omit_at_default=True)  # relative error of the assumed D: D (1 + e)
    mismatch_tau: float = recorded_field(0.0, omit_at_default=True)  # of the assumed particle lifetime
    mismatch_V: float = recorded_field(0.0, omit_at_default=True)  # of the assumed wind speed
    mismatch_chi_deg: float = recorded_field(0.0, omit_at_default=True)  # error of the assumed wind direction, deg
    mismatch_draw: str = recorded_field("fixed", omit_at_default=True)  # "fixed" as given; "uniform": per scenario
    meander_std_deg: float = recorded_field(0.0, omit_at_default=True)  # std of the true wind direction, deg
    meander_corr_steps: float = recorded_field(20.0, omit_at_default=True)  # that meander's correlation, steps
    # The boundary rule (BOUNDARY_RULES): "suite" (default) or "clip".
    boundary: str = recorded_field("suite", omit_at_default=True)

    def __post_init__(self) -> None:
        check_name("env name", self.name)
        w = self.name

        def put(field: str, value) -> None:
            object.__setattr__(self, field, value)

        for field, low in _INTS.items():
            v = getattr(self, field)
            if not is_int(v) or v < low:
                raise EnvSpecError(w, field, v, f"must be an integer >= {low} (a whole number without a "
                                                "decimal point)")
            put(field, int(v))
        for field, (positive, unit) in _FLOATS.items():
            v = getattr(self, field)
            ok = is_real(v) and math.isfinite(v) and (v > 0 if positive else v >= 0)
            if not ok:
                raise EnvSpecError(w, field, v, f"must be a finite number {'>' if positive else '>='} 0{unit}")
            put(field, float(v))
        for field in _RANGES:
            put(field, _check_range(w, field, getattr(self, field)))
        if not isinstance(self.description, str):
            raise EnvSpecError(w, "description", self.description, "must be a string")
        if not (isinstance(self.convergence_metric, str) and self.convergence_metric in CONVERGENCE_METRICS):
            raise EnvSpecError(w, "convergence_metric", self.convergence_metric,
                               f"must be one of {', '.join(CONVERGENCE_METRICS)}")
        for field in ("start", "source"):
            pos = getattr(self, field)
            if pos is None:
                continue
            expected = (f"must be None (uniform over the area) or an (x, y) pair of finite numbers inside "
                        f"the area x {list(self.x_range)}, y {list(self.y_range)}")
            if not (isinstance(pos, (list, tuple)) and len(pos) == 2 and all(is_real(x) for x in pos)):
                raise EnvSpecError(w, field, pos, expected)
            xy = (float(pos[0]), float(pos[1]))
            if not (math.isfinite(xy[0]) and math.isfinite(xy[1]) and self.contains(*xy)):
                raise EnvSpecError(w, field, pos, expected.replace("must be", "lies outside the area; it must be"))
            put(field, xy)
        self._check_model_fields(put)
        if not (isinstance(self.boundary, str) and self.boundary in BOUNDARY_RULES):
            raise EnvSpecError(w, "boundary", self.boundary, f"must be one of {', '.join(BOUNDARY_RULES)}")

    def _check_model_fields(self, put) -> None:
        """Validate and normalise the model-mismatch fields (module docstring)."""
        w = self.name
        draw = self.mismatch_draw
        if not (isinstance(draw, str) and draw in MISMATCH_DRAWS):
            raise EnvSpecError(w, "mismatch_draw", draw, f"must be one of {', '.join(MISMATCH_DRAWS)}")
        uniform = draw == "uniform"
        big = MAX_RELATIVE_ERROR
        rules = {  # field: (low, low allowed, high, high allowed, what it means)
            "mismatch_D": (-1.0, False, 1.0 if uniform else big, not uniform, "a relative error"),
            "mismatch_tau": (-1.0, False, 1.0 if uniform else big, not uniform, "a relative error"),
            "mismatch_V": (-1.0, True, 1.0 if uniform else big, True, "a relative error"),
            "mismatch_chi_deg": (-180.0, True, 180.0, True, "an angle error in degrees"),
            "meander_std_deg": (0.0, True, 180.0, True, "a standard deviation in degrees"),
            "meander_corr_steps": (0.0, False, math.inf, False, "a correlation time in steps"),
        }
        for field, (lo, lo_ok, hi, hi_ok, what) in rules.items():
            v = getattr(self, field)
            ok = is_real(v) and math.isfinite(v) and (v >= lo if lo_ok else v > lo) and (v <= hi if hi_ok else v < hi)
            if not ok:
                bounds = f"{'[' if lo_ok else '('}{lo:g}, {hi:g}{']' if hi_ok else ')'}"
                extra = " (with mismatch_draw = uniform the error is drawn from [-|e|, +|e|])" if uniform else ""
                raise EnvSpecError(w, field, v, f"must be {what}, a finite number in {bounds}{extra}")
            put(field, float(v))

    @property
    def has_mismatch(self) -> bool:
        """True when the filter's model differs from the truth (an error or a meander is set)."""
        return any(getattr(self, f) != d for f, d in MODEL_FIELDS.items() if f not in ("mismatch_draw",
                                                                                     "meander_corr_steps"))

    @property
    def area(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) in m."""
        return (*self.x_range, *self.y_range)

    def contains(self, x: float, y: float) -> bool:
        """True when (x, y) lies inside the closed search area."""
        return self.x_range[0] <= x <= self.x_range[1] and self.y_range[0] <= y <= self.y_range[1]

    def to_dict(self) -> dict:
        """Every field, except the model-mismatch and rule fields that hold their defaults (module
        docstring; their record rule, ``config_records.config_to_dict``)."""
        return config_to_dict(self)

    def fingerprint(self) -> str:
        """sha256 of the resolved spec: results made under another spec are refused on resume."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()[:16]

    def replace(self, **changes) -> EnvSpec:
        """A copy with some fields changed (validated again)."""
        names = [f.name for f in fields(self)]
        unknown = [k for k in changes if k not in names]
        if unknown:
            raise ValueError(f"unknown env field(s) {', '.join(unknown)}: choose from {', '.join(names)}")
        return EnvSpec(**{**self.to_dict(), **changes})


MODEL_FIELDS.update({f.name: f.default for f in fields(EnvSpec) if f.name.startswith(("mismatch_", "meander_"))})
RULE_FIELDS.update({f.name: f.default for f in fields(EnvSpec) if f.name == "boundary"})

PRESETS = ("env1", "env2", "real_a", "real_b")
_ALIASES = {"1": "env1", "2": "env2", "a": "real_a", "b": "real_b"}


def resolve_env_name(name: str) -> str:
    """Map the CLI's short names ("2", "env2", "real_a", "a") to a preset name."""
    key = str(name).strip().lower()
    key = _ALIASES.get(key, key)
    if key not in PRESETS:
        raise ValueError(f"unknown env {name!r}: choose one of {', '.join(PRESETS)} (or 1, 2), or a .toml path")
    return key


#: TOML layout: table -> {key: EnvSpec field}; None = top-level keys.  Optional tables / keys below.
_TOML = {
    None: {"name": "name", "version": "version", "description": "description"},
    "area": {"x": "x_range", "y": "y_range"},
    "episode": {"step_length": "step_length", "max_steps": "max_steps", "success_radius": "success_radius",
                "train_success_radius": "train_success_radius", "boundary": "boundary"},
    "start": {"position": "start"},
    "source": {"position": "source"},
    "ranges": {"q": "q_range", "tau": "tau_range", "D": "D_range", "V": "V_range", "chi_deg": "chi_deg_range"},
    "sensor": {"sigma_env": "sigma_env", "beta": "beta"},
    "filter": {"n_particles": "n_particles", "q_prior": "q_prior", "convergence_metric": "convergence_metric",
               "convergence_threshold": "convergence_threshold"},
    "mismatch": {"D": "mismatch_D", "tau": "mismatch_tau", "V": "mismatch_V", "chi_deg": "mismatch_chi_deg",
                 "draw": "mismatch_draw"},
    "meander": {"std_deg": "meander_std_deg", "corr_steps": "meander_corr_steps"},
}
_OPTIONAL_TABLES = ("start", "source", "mismatch", "meander")
#: (table, key) pairs that may be left out; every key of the model tables may.
_OPTIONAL_KEYS = {(None, "description"), ("episode", "train_success_radius"), ("episode", "boundary"),
                  ("start", "position"),
                  ("source", "position"), *(("mismatch", k) for k in _TOML["mismatch"]),
                  *(("meander", k) for k in _TOML["meander"])}
_TOML_KEY = {f: (k if t is None else f"[{t}] {k}") for t, keys in _TOML.items() for k, f in keys.items()}
_FIX = "compare with ste_bench/envs/env1.toml"


def env_from_toml_text(text: str, where: str) -> EnvSpec:
    """Parse one preset's TOML text into a validated ``EnvSpec``; ``where`` names the source in errors."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{where}: not valid TOML ({err}); {_FIX}") from None
    values: dict = {}
    for table, keys in _TOML.items():
        if table is None:
            section = data
        elif table not in data:
            if table in _OPTIONAL_TABLES:
                continue
            raise ValueError(f"{where}: missing key '{table}' (the [{table}] table); {_FIX}")
        else:
            section = data[table]
            if not isinstance(section, dict):
                raise ValueError(f"{where}: `{table}` must be a table ([{table}] followed by its keys), not "
                                 f"{describe_value(section)}; {_FIX}")
            extra = [k for k in section if k not in keys]
            if extra:
                raise ValueError(f"{where}: unknown key(s) {', '.join(map(repr, extra))} in [{table}]: choose "
                                 f"from {', '.join(keys)}; {_FIX}")
        for key, field in keys.items():
            if key in section:
                values[field] = section[key]
            elif (table, key) not in _OPTIONAL_KEYS:
                label = key if table is None else f"[{table}] {key}"
                raise ValueError(f"{where}: missing key '{key}' ({label}); {_FIX}")
    unknown = [k for k in data if k not in _TOML and k not in _TOML[None]]
    if unknown:
        raise ValueError(f"{where}: unknown key or table {', '.join(map(repr, unknown))}; {_FIX}")
    values.setdefault("description", "")
    values.setdefault("start", None)
    values.setdefault("source", None)
    if "train_success_radius" not in values:
        values["train_success_radius"] = values["success_radius"]
    check_name("env name", values["name"], where=where)
    try:
        return EnvSpec(**values)
    except EnvSpecError as err:
        raise ValueError(f"{where}: {_TOML_KEY[err.field]} = {describe_value(err.value)} {err.expected}; "
                         "fix the file") from None


def load_env(name_or_path: str | Path) -> EnvSpec:
    """Load a preset by name ("env2", "2", "real_a") or a custom environment from a .toml path."""
    text_name = str(name_or_path)
    if Path(text_name).suffix.lower() == ".toml":
        path = Path(text_name)
        where = f"env file {path}"
        if path.is_dir():
            raise ValueError(f"{where} is a directory, not a TOML file; give a file such as "
                             "ste_bench/envs/env1.toml")
        if not path.is_file():
            raise ValueError(f"{where} does not exist; give an existing .toml file or a preset "
                             f"({', '.join(PRESETS)})")
        try:
            raw = path.read_bytes()
        except OSError as err:
            raise ValueError(f"{where} cannot be read ({err.strerror or err}); check its permissions") from None
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as err:
            raise ValueError(f"{where} is not UTF-8 text (undecodable byte at offset {err.start}); give a TOML "
                             "text file such as ste_bench/envs/env1.toml") from None
        return env_from_toml_text(text, where)
    preset = resolve_env_name(text_name)
    text = resources.files(__name__).joinpath(f"{preset}.toml").read_text()
    return env_from_toml_text(text, f"preset {preset}")
