"""``--env-set KEY=VALUE``: overrides of ``EnvSpec`` fields, validated like every other way in.

A bad value is refused in one line naming the option, the field and what is expected, e.g.
``--env-set n_particles=2.5: must be an integer >= 2 (a whole number without a decimal point)``.
"""

from __future__ import annotations

import dataclasses

from ..config_values import parse_config_value, split_config
from . import EnvSpec, EnvSpecError

#: EnvSpec fields that shape scenario sampling: changing one invalidates the frozen eval set.
_SCENARIO_FIELDS = ("x_range", "y_range", "start", "source", "q_range", "tau_range", "D_range", "V_range",
                    "chi_deg_range")
#: Fields that identify the env rather than configure it.
_FIXED_FIELDS = ("name", "version", "description")


def apply_env_overrides(env: EnvSpec, items: list[str], frozen: bool) -> EnvSpec:
    """``--env-set KEY=VALUE`` overrides of EnvSpec fields (e.g. convergence_metric=normalised_std).

    Fields that shape scenario sampling are refused with the frozen set (its scenarios were drawn
    under the preset's ranges); draw fresh scenarios with ``--seed S`` to change them.  Raises
    ValueError (``EnvSpecError`` for a value the spec refuses) naming ``--env-set KEY``.
    """
    if not items:
        return env
    fields = [f.name for f in dataclasses.fields(env)]  # to_dict leaves out the model fields at their defaults
    editable = ", ".join(k for k in fields if k not in _FIXED_FIELDS)
    changes, raws = {}, {}
    for key, raw in split_config(items, "--env-set"):
        if key not in fields or key in _FIXED_FIELDS:
            raise ValueError(f"--env-set {key}: not an editable env field; choose one of {editable}")
        if frozen and key in _SCENARIO_FIELDS:
            raise ValueError(f"--env-set {key} changes how scenarios are drawn, so the frozen eval set no "
                             "longer fits; add --seed S to draw fresh scenarios under the new value")
        try:
            value = parse_config_value(raw)
        except ValueError as err:
            raise ValueError(f"--env-set {key}: {err}") from None
        changes[key] = tuple(value) if isinstance(value, list) else value
        raws[key] = raw
    try:
        return env.replace(**changes)
    except EnvSpecError as err:
        if err.field not in raws:  # e.g. a fixed source that a new x_range leaves outside the area
            raise ValueError(f"--env-set {', '.join(raws)}: {err}") from None
        raw = raws[err.field]
        got = ""
        if isinstance(err.value, str):
            got = (" (got a quoted string: write the value without quotes)" if raw[:1] in "\"'"
                   else f" (got the word {raw!r})")
        raise ValueError(f"--env-set {err.field}={raw}: {err.expected}{got}") from None
