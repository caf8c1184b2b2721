"""The watcher of a run that can be ended from outside (``runner/orphan_watch.py``): when the run's
process is gone before it stamped its record, the watcher stamps it "failed" with the rows it kept and
prints one line; when the run ends by itself, the watcher touches nothing."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from ste_bench.runner import orphan_watch, records


def _folder(tmp_path: Path, status: str = "running", rows: int = 3) -> Path:
    d = tmp_path / "R" / "env1" / "infotaxis"
    d.mkdir(parents=True)
    manifest = {"config": {"variant": "default"},
                "runs": [{"started": "2026-01-01T00:00:00+00:00", "status": "complete", "n_new": 2},
                         {"started": "2026-01-02T00:00:00+00:00", "status": status, "n_new": None}]}
    (d / records.MANIFEST_NAME).write_text(json.dumps(manifest))
    (d / records.CSV_NAME).write_text(records.HEADER_LINE + "".join(f"row {i}\n" for i in range(rows)) + "part")
    return d


def test_the_names_it_keeps_literal_are_the_records_names():
    assert (orphan_watch.MANIFEST_NAME, orphan_watch.CSV_NAME, orphan_watch.LOCK_NAME) == (
        records.MANIFEST_NAME, records.CSV_NAME, records.LOCK_NAME)


def test_an_orphaned_record_is_stamped_failed_with_the_rows_it_kept(tmp_path):
    d = _folder(tmp_path)
    line = orphan_watch.stamp_orphan(d, 1, "2026-01-02T00:00:00+00:00", rows_before=2)
    assert line.startswith("ste-bench: error: the run ended without finishing") and "1 rows kept" in line
    run = json.loads((d / records.MANIFEST_NAME).read_text())["runs"][1]
    assert run["status"] == "failed" and run["n_new"] == 1 and "watcher" in run["note"] and run["finished"]


def test_a_finished_or_another_record_is_left_alone(tmp_path):
    d = _folder(tmp_path, status="complete")
    before = (d / records.MANIFEST_NAME).read_bytes()
    assert orphan_watch.stamp_orphan(d, 1, "2026-01-02T00:00:00+00:00", 0) is None
    assert orphan_watch.stamp_orphan(d, 0, "2026-01-02T00:00:00+00:00", 0) is None  # another run's time
    assert orphan_watch.stamp_orphan(d, 7, "2026-01-02T00:00:00+00:00", 0) is None
    assert (d / records.MANIFEST_NAME).read_bytes() == before


def test_a_run_that_says_done_leaves_the_folder_untouched(tmp_path):
    d = _folder(tmp_path)
    before = (d / records.MANIFEST_NAME).read_bytes()
    watcher = orphan_watch.watch(d, 1, "2026-01-02T00:00:00+00:00")
    orphan_watch.release(watcher)
    assert watcher.returncode == 0 and (d / records.MANIFEST_NAME).read_bytes() == before


def test_a_run_killed_from_outside_is_stamped_by_its_watcher_and_named_in_one_line(tmp_path):
    """A stand-in for Ray exiting its driver: a process that starts the watcher, then is killed (-9)."""
    d = _folder(tmp_path)
    csv = d / records.CSV_NAME
    csv.write_text(records.HEADER_LINE + "row 0\n")
    script = ("import sys, time; from pathlib import Path; from ste_bench.runner import orphan_watch; "
              f"w = orphan_watch.watch(Path({str(d)!r}), 1, '2026-01-02T00:00:00+00:00'); "
              f"open({str(csv)!r}, 'a').write('row 1\\nrow 2\\n'); "  # two rows after the watcher counted
              "print('started', flush=True); time.sleep(60)")
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])})
    assert proc.stdout.readline().strip() == "started"
    os.kill(proc.pid, signal.SIGKILL)
    _, err = proc.communicate(timeout=30)  # stderr closes when the watcher, which shares it, exits too
    assert err.strip().splitlines() == [line for line in err.strip().splitlines() if "ste-bench: error:" in line]
    assert "the run ended without finishing" in err and "2 rows kept" in err, err
    deadline = time.monotonic() + 10
    while json.loads((d / records.MANIFEST_NAME).read_text())["runs"][1]["status"] == "running":
        assert time.monotonic() < deadline
        time.sleep(0.1)
    assert json.loads((d / records.MANIFEST_NAME).read_text())["runs"][1]["n_new"] == 2


def test_a_failed_runs_watcher_waits_for_the_normal_exit_then_leaves_the_folder_untouched(tmp_path):
    d = _folder(tmp_path)
    before = (d / records.MANIFEST_NAME).read_bytes()
    watcher = orphan_watch.watch(d, 1, "2026-01-02T00:00:00+00:00")
    orphan_watch.release(watcher, at_exit=True)
    assert watcher.poll() is None and watcher in orphan_watch._AT_EXIT  # still watching until the exit
    orphan_watch._release_at_exit()
    assert watcher.returncode == 0 and not orphan_watch._AT_EXIT
    assert (d / records.MANIFEST_NAME).read_bytes() == before
