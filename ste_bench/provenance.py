"""Provenance of everything ste-bench writes: commit, package versions, timestamps, atomic JSON.

One module for the results runner (``runner/records.py``) and for training (``agents/common``), so a
results manifest and a training manifest record the same facts in the same way.

* ``git_commit()``: the checkout's HEAD, with ``-dirty`` when tracked files are modified.
* ``versions()``: Python, NumPy, Numba, ste-bench and the platform.
* ``now_iso()``: UTC time to the second.
* ``jsonable(obj)``: a JSON round trip, so tuples/lists and other spellings of one config compare equal.
* ``write_json_atomic(path, data)``: temp file + rename; a failure (read-only folder, full disk)
  removes the temp file and raises ``OSError``, so no ``*.tmp`` is ever left behind.
* ``read_json_file(path, error, fix)``: a JSON object, None when absent, ``error`` naming ``fix`` when
  unreadable.
"""

from __future__ import annotations

import errno
import json
import os
import platform
import subprocess
from datetime import UTC, datetime
from pathlib import Path


def git_commit() -> str:
    """HEAD of the checkout that holds this package (``-dirty`` when tracked files of the package itself
    changed: results, docs or scripts being edited say nothing about the code that made a row), or
    ``"unknown"`` when it is not a git checkout or git is missing."""
    try:
        here = Path(__file__).resolve().parent
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True,
                             timeout=5, check=False)
        commit = out.stdout.strip()
        if out.returncode != 0 or not commit:
            return "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", "."], cwd=here,
                               capture_output=True, text=True, timeout=5, check=False)
        return commit + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def cpu_kind() -> str:
    """The processor as the compiled code sees it: LLVM's name for the host CPU (what Numba compiles
    for) and the widest SIMD target NumPy dispatches to, e.g. ``"znver5 / numpy AVX512_SPR"``.

    Why it is recorded: the same code and seeds give the same rows bit for bit on one kind of CPU, but
    not across kinds (Numba's vectorised reductions under fastmath and NumPy's SIMD kernels round
    differently with another vector width), so a row that differs in its last digits on another kind
    says nothing about the code.  ``scripts/check_reproduces.py`` compares a folder only on the kind
    that made it."""
    try:
        import llvmlite.binding as llvm

        host = llvm.get_host_cpu_name()
    except Exception:  # noqa: BLE001 - provenance must never fail a run
        host = platform.machine() or "unknown"
    try:
        import numpy

        dispatch = numpy._core._multiarray_umath.__cpu_dispatch__
        features = numpy._core._multiarray_umath.__cpu_features__
        widest = [f for f in dispatch if features.get(f)]
        simd = widest[-1] if widest else "baseline"
    except Exception:  # noqa: BLE001
        simd = "unknown"
    return f"{host} / numpy {simd}"


def versions() -> dict:
    """Versions of the interpreter and the core packages, the platform string and the CPU kind."""
    import numba
    import numpy

    from . import __version__

    return {"python": platform.python_version(), "numpy": numpy.__version__, "numba": numba.__version__,
            "ste_bench": __version__, "platform": platform.platform(), "cpu": cpu_kind()}


def now_iso() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def jsonable(obj):
    """A JSON round trip, so tuples/lists and other spellings of the same config compare equal."""
    return json.loads(json.dumps(obj, sort_keys=True, default=str))


def write_json_atomic(path: str | Path, data: dict) -> None:
    """Write ``data`` as JSON atomically (temp file + rename) so a kill never leaves half a file.

    When the disk is full and a reserve lies beside ``path`` (``reserve_space``), the reserve is given
    up and the write tried once more: the last word of a run on a full disk still reaches its manifest.

    Raises:
        OSError: the folder is read-only, the disk is full (and no reserve frees enough), ...; the temp
            file is removed first.
    """
    text = json_text(data)
    try:
        write_text_atomic(path, text)
    except OSError as err:
        reserve = reserve_path(path)
        if err.errno not in (errno.ENOSPC, errno.EDQUOT) or not reserve.exists():
            raise
        reserve.unlink()
        write_text_atomic(path, text)


#: Bytes a reserve holds beyond the manifest it is for: what a run adds by its end (status, times, counts,
#: a training's snapshot table).
RESERVE_MARGIN = 16384


def reserve_path(path: str | Path) -> Path:
    """The hidden file beside ``path`` that holds its reserve (``reserve_space``)."""
    path = Path(path)
    return path.with_name(f".{path.name}.reserve")


def reserve_space(path: str | Path, data: dict) -> None:
    """Hold the space the manifest ``path`` will need at the end of a run: a hidden file of its size
    plus ``RESERVE_MARGIN`` bytes, given up by ``write_json_atomic`` when the disk is full (so a run
    that filled the disk can still stamp itself failed) and by ``release_space`` at the run's end.

    Raises:
        OSError: the disk is already too full to hold it (nothing is left behind).
    """
    reserve = reserve_path(path)
    try:
        with open(reserve, "wb") as fh:
            fh.write(b"\0" * (len(json_text(data).encode()) + RESERVE_MARGIN))
    except OSError as err:
        reserve.unlink(missing_ok=True)
        raise OSError(err.errno, err.strerror or str(err), str(reserve)) from err


def release_space(path: str | Path) -> None:
    """Remove the reserve beside ``path``, if any."""
    reserve_path(path).unlink(missing_ok=True)


def json_text(data: dict) -> str:
    """The text ``write_json_atomic`` writes for ``data`` (indented JSON, a final newline)."""
    return json.dumps(data, indent=2, sort_keys=False, default=str) + "\n"


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` atomically (temp file + rename): the old file stays whole until the new one is.

    Raises:
        OSError: the folder is read-only, the disk is full, ...; the temp file is removed first.
    """
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError as err:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise OSError(err.errno, err.strerror or str(err), str(path)) from err


def read_json_file(path: str | Path, error: type[Exception], fix: str) -> dict | None:
    """A JSON object from ``path``; None when the file does not exist; ``error(message)`` naming
    ``fix`` when it is unreadable or not an object.  Shared by results and training manifests."""
    path = Path(path)
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise error(f"{path} is not valid JSON ({type(err).__name__}: {err}); {fix}") from None
    if not isinstance(data, dict):
        raise error(f"{path} is not a JSON object; {fix}")
    return data
