"""The last word of a run whose process was ended from outside: stamp its record and say so in one line.

Why: a run on Ray can be ended by Ray itself (the driver's raylet lost: Ray exits the process at once, no
``finally`` runs), which would leave the run record "running" and only Ray's own lines on the console.
``watch(directory, ...)`` starts this file as a separate small process (the standard library and
``provenance`` only, none of the runner, so it starts in a fraction of a second) that waits on a pipe
from the run.  The run says "done" on its way out, whatever its status; when the pipe closes
without it, the run's process is gone, so the watcher takes the folder's lock (released by the kernel
with the dead process), stamps the run record "failed" with the rows it kept and a note, and prints

    ste-bench: error: the run ended without finishing (its process was ended from outside, e.g. Ray
    lost its node): N rows kept in DIR; rerun the same command to resume   (on one line)

Run as ``python orphan_watch.py DIR RUN_INDEX STARTED`` with the pipe on stdin; it counts the rows already in
DIR first and says ``ready`` on stdout.
"""

from __future__ import annotations

import atexit
import fcntl
import json
import os
import subprocess
import sys
import time
from pathlib import Path

if __name__ == "__main__":  # run as a file: the package of this checkout, not another install
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from ste_bench import provenance  # noqa: E402  (stdlib only, and the lazy package facade)

#: The message the run sends on its way out: nothing to do.
DONE = b"done\n"
#: How long the watcher waits for the folder's lock once the run's process is gone (s).
LOCK_WAIT_S = 10.0
# The names records.py gives these files (kept literal: importing the runner takes half a second).
MANIFEST_NAME, CSV_NAME, LOCK_NAME = "manifest.json", "episodes.csv", ".ste-bench.lock"


def watch(directory: Path, run_index: int, started: str) -> subprocess.Popen:
    """Start the watcher of the run record ``run_index`` (its ``started`` time) of ``directory``'s
    manifest, before the run appends that record or writes a row; tell it ``done`` with ``release``.
    Returns once the watcher has counted the rows already there (its first line on stdout)."""
    watcher = subprocess.Popen([sys.executable, __file__, str(directory), str(run_index), started],
                               stdin=subprocess.PIPE, stdout=subprocess.PIPE, start_new_session=True)
    watcher.stdout.readline()  # "ready": the rows before the run are counted
    watcher.stdout.close()
    return watcher


#: Watchers of failed runs, released at the interpreter's normal exit (``release(..., at_exit=True)``).
_AT_EXIT: list[subprocess.Popen] = []


def release(watcher: subprocess.Popen, at_exit: bool = False) -> None:
    """The run ends by itself: the watcher exits without touching anything.  ``at_exit``: not before the
    interpreter's normal exit (a failed run: its error line is printed after the run returns, and Ray can
    still end the process before that; then the watcher says it)."""
    if at_exit:
        if not _AT_EXIT:
            atexit.register(_release_at_exit)
        _AT_EXIT.append(watcher)
        return
    try:
        watcher.stdin.write(DONE)
        watcher.stdin.close()
    except OSError:
        pass
    try:
        watcher.wait(timeout=5)
    except subprocess.TimeoutExpired:
        watcher.kill()


def _release_at_exit() -> None:
    while _AT_EXIT:
        release(_AT_EXIT.pop())


def _rows(directory: Path) -> int:
    try:
        data = (directory / CSV_NAME).read_bytes()
    except OSError:
        return 0
    return max(data.count(b"\n") - 1, 0)  # complete lines, less the header


def _lock(directory: Path):
    fd = os.open(directory / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    deadline = time.monotonic() + LOCK_WAIT_S
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return fd
        except BlockingIOError:
            if time.monotonic() > deadline:
                os.close(fd)
                return None
            time.sleep(0.1)


def stamp_orphan(directory: Path, run_index: int, started: str, rows_before: int) -> str | None:
    """After the run's process is gone without saying "done": stamp its record "failed" if it is still
    "running", and return the console line; None when there is nothing to say (the run completed, the
    record is not this run's, or another process holds the folder now)."""
    if not (directory / MANIFEST_NAME).exists():  # the run was refused before it made a record
        return None
    fd = _lock(directory)
    if fd is None:
        return None
    try:
        path = directory / MANIFEST_NAME
        manifest = json.loads(path.read_text())
        runs = manifest.get("runs") or []
        if not (0 <= run_index < len(runs)) or runs[run_index].get("started") != started:
            return None
        run = runs[run_index]
        if run.get("status") == "running":
            kept = max(_rows(directory) - rows_before, 0)
            run.update(finished=provenance.now_iso(), status="failed", n_new=kept,
                       note="the process ended without finishing (ended from outside, e.g. Ray lost its node); "
                            "stamped by its watcher")
            provenance.write_json_atomic(path, manifest)  # gives up the run's reserve on a full disk
            provenance.release_space(path)
            return (f"ste-bench: error: the run ended without finishing (its process was ended from outside, e.g. "
                    f"Ray lost its node): {kept} rows kept in {directory}; rerun the same command to resume")
        if run.get("status") in ("failed", "interrupted"):  # stamped, but the process ended before it said why
            return (f"ste-bench: error: the run {run['status']} and its process was ended from outside before it "
                    f"could say why (e.g. Ray lost its node): {run.get('n_new')} rows kept in {directory}; rerun the "
                    "same command to resume")
        return None
    finally:
        os.close(fd)


def main(argv: list[str]) -> int:
    directory, run_index, started = Path(argv[0]), int(argv[1]), argv[2]
    rows_before = _rows(directory)
    print("ready", flush=True)
    sys.stdout.close()
    message = sys.stdin.buffer.read()  # blocks until the run says done or its process is gone
    if message == DONE:
        return 0
    try:
        line = stamp_orphan(directory, run_index, started, rows_before)
    except (OSError, ValueError) as err:
        line = f"ste-bench: error: the run ended without finishing and its record in {directory} could not be " \
               f"stamped ({err}); rerun the same command to resume"
    if line:
        print(line, file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
