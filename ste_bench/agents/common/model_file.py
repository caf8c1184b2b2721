"""Loading a checkpoint's model.zip without running code from it.

SB3's ``load`` unpickles (cloudpickle) every entry of the zip's ``data`` JSON that carries a
``":serialized:"`` key (the spaces, the policy and buffer classes, schedules, numpy arrays ...), so a
payload placed there runs on loading.  SB3 skips deserialising any key given in ``custom_objects``, so
``load_model`` reads the ``data`` JSON itself (``zipfile`` + ``json``: nothing is unpickled) and passes
a value from code for every serialized key (``SB3Planner.checkpoint_objects``: the spaces from the
encoder and the action set, the classes from the model class, the config objects from the manifest's
config, and ``None`` for the entries SB3 rebuilds on loading or at the next ``learn``).  A serialized
key it has no value for is refused in one line (``CheckpointError`` naming the file and the key), as is
a model whose readable space fields (shape, dtype, action count) or step count differ from what the
config and the manifest say.  The tensors (``*.pth`` members) are read by SB3 with
``torch.load(..., weights_only=True)``, which refuses anything but tensors and plain containers.

The bytes are read once: the sha256 the manifest records is checked on them, and the same bytes are
scanned and loaded, so the file cannot change between the check and the load.

Torch-free at import (SB3 is imported by ``load_model`` only).
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .checkpoint import CheckpointError

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

SERIALIZED = ":serialized:"
#: Entries of ``data`` that select code by name in SB3's ``load`` even as plain JSON (``env``: a string
#: would be ``gym.make``'s id; ``tensorboard_log``: a folder ``learn`` writes into); always replaced.
ALWAYS_REPLACED = {"env": None, "tensorboard_log": None}


def saved_data(model_bytes: bytes, where: str | Path) -> dict[str, Any]:
    """The ``data`` JSON of a model.zip's bytes as plain JSON (nothing unpickled).

    Raises:
        CheckpointError: not a zip, no ``data`` entry, or an entry that is not a JSON object.
    """
    try:
        with zipfile.ZipFile(io.BytesIO(model_bytes)) as archive:
            raw = archive.read("data")
        data = json.loads(raw.decode("utf-8"))
    except (zipfile.BadZipFile, KeyError, UnicodeDecodeError, json.JSONDecodeError, OSError, ValueError) as err:
        raise CheckpointError(f"{where} cannot be loaded (its saved data is unreadable: {type(err).__name__}: "
                              f"{_first_line(err)}); retrain it with `ste-bench train`") from None
    if not isinstance(data, dict):
        raise CheckpointError(f"{where} cannot be loaded (its saved data is not a JSON object); retrain it")
    return data


def serialized_keys(data: dict[str, Any]) -> list[str]:
    """The keys SB3's ``load`` would unpickle: a dict value with a ``":serialized:"`` key (SB3's test)."""
    return [key for key, value in data.items() if isinstance(value, dict) and SERIALIZED in value]


def _readable(space) -> dict[str, Any]:
    """The fields SB3 writes in plain JSON beside a pickled gymnasium space, as ``space`` has them."""
    out: dict[str, Any] = {"_shape": list(space.shape) if space.shape is not None else None,
                           "dtype": str(space.dtype)}
    if hasattr(space, "n"):
        out["n"] = str(space.n)
    return out


def check_spaces(data: dict[str, Any], objects: dict[str, Any], where: str | Path) -> None:
    """The readable fields of the saved spaces (shape, dtype, action count) must be those of the
    spaces the config makes (``objects``); a model of another encoder or action set is refused."""
    for key, what in (("observation_space", "inputs"), ("action_space", "actions")):
        saved, expected = data.get(key), objects.get(key)
        if not isinstance(saved, dict) or expected is None:
            continue
        want = _readable(expected)
        for field, value in want.items():
            if field in saved and saved[field] != value:
                shown = {"_shape": "shape", "n": "count"}.get(field, field)
                raise CheckpointError(f"{where}: the model's {what} have {shown} {saved[field]} but the config makes "
                                      f"{value} ({expected}); retrain the checkpoint")


def check_against_manifest(data: dict[str, Any], manifest: dict | None, where: str | Path) -> None:
    """The model's step count and seed are the manifest's (a model.zip of another training refused)."""
    if not manifest:
        return
    for key, field in (("num_timesteps", "env_steps"), ("seed", "seed")):
        if key in data and field in manifest and data[key] != manifest[field]:
            raise CheckpointError(f"{where}: the model's {key} {data[key]!r} is not its manifest's {field} "
                                  f"{manifest[field]!r}; the folder mixes two trainings: retrain it")


def load_model(model_class: type[BaseAlgorithm], model_bytes: bytes, where: str | Path, objects: dict[str, Any],
               manifest: dict | None = None) -> BaseAlgorithm:
    """``model_class.load`` of ``model_bytes`` on the CPU, every serialized entry taken from ``objects``.

    Raises:
        CheckpointError: a serialized entry ``objects`` has no value for (named), spaces or a step
            count that differ from the config's and the manifest's, or a file SB3 cannot load (one line).
    """
    data = saved_data(model_bytes, where)
    missing = [key for key in serialized_keys(data) if key not in objects and key not in ALWAYS_REPLACED]
    if missing:
        raise CheckpointError(f"{where}: its saved entry {missing[0]!r} is pickled Python, which ste-bench never "
                              "unpickles (it could run code); retrain the checkpoint with `ste-bench train`")
    check_spaces(data, objects, where)
    check_against_manifest(data, manifest, where)
    try:
        return model_class.load(io.BytesIO(model_bytes), device="cpu", custom_objects={**objects, **ALWAYS_REPLACED})
    except Exception as err:  # SB3 and torch raise many types for a damaged or hostile zip
        raise CheckpointError(f"{where} cannot be loaded ({type(err).__name__}: {_first_line(err)}); retrain it with "
                              "`ste-bench train`") from None


def _first_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    line = text[0] if text else ""
    return line if len(line) <= 200 else line[:197] + "..."


__all__ = ["load_model", "saved_data", "serialized_keys"]
