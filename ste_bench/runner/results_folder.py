"""One results folder as an object: where an evaluation's rows go, the config it is bound to, what is
already in it, and the one way to write into it.  ``evaluate`` and the sweep talk to this object; the
file-level rules (manifest, lock, rows, repair) are ``records``'.

A folder is bound to ``records.resolved_config`` of (env, planner, its config, variant, scenario source)
and lives at ``records.run_dir(out, env, planner, variant)``: ``ResultsFolder.bind`` works both out once.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from . import orphan_watch, records


@dataclass(frozen=True)
class ResultsFolder:
    """A results folder and the config its rows must be made with.

    Attributes:
        directory: ``OUT/<env>/<planner>[__<variant>]``.
        config: the resolved config (``records.resolved_config``) the folder is, or will be, bound to.
    """

    directory: Path
    config: dict

    @classmethod
    def bind(cls, out_dir: str | Path, env, planner, planner_config: dict, variant: str,
             scenario_source: dict) -> ResultsFolder:
        """The folder of ``planner`` (built from ``planner_config``) on ``env`` under ``variant``, bound to
        the scenario source ``{"kind": "frozen"}`` or ``{"kind": "seed", "seed": S}``."""
        return cls(records.run_dir(out_dir, env.name, planner.name, variant),
                   records.resolved_config(env, planner, planner_config, variant, scenario_source))

    def _has_files(self) -> bool:
        d = self.directory
        return d.exists() and ((d / records.MANIFEST_NAME).exists() or (d / records.CSV_NAME).exists())

    def holds_all(self, ids: list[int]) -> bool:
        """True when the folder is bound to this config and has a complete row for every id (reads only;
        works on a read-only copy).  Raises ``records.ResultsError`` for another config or a corrupt file."""
        if not self.directory.exists() or records.check_compatible(self.directory, self.config) is None:
            return False
        done, truncated = records.done_ids(self.directory, self.config)
        return not truncated and set(ids) <= done

    def state(self, ids: list[int]) -> tuple[str, str, int]:
        """What an evaluation of ``ids`` would do here: ``("evaluate", detail, n)`` (n scenarios to run),
        ``("skip", detail, 0)`` (every row is there) or ``("stale", why, len(ids))`` (bound to another
        config, or a manifest that cannot be read).  Reads only.  Raises ``records.ResultsError`` for a
        corrupt episodes.csv."""
        if not self._has_files():
            return "evaluate", f"{len(ids)} episodes", len(ids)
        try:
            records.check_compatible(self.directory, self.config)
        except records.ResultsError as err:
            return "stale", " ".join(str(err).split()), len(ids)
        if not (self.directory / records.CSV_NAME).exists():
            return "evaluate", f"{len(ids)} episodes", len(ids)
        have, truncated = records.done_ids(self.directory, self.config)  # a corrupt file raises: a failed cell
        missing = [i for i in ids if i not in have]
        if not missing:
            return "skip", f"{len(ids)}/{len(ids)} rows", 0
        extra = " (repairs a truncated last row)" if truncated else ""
        return "evaluate", f"{len(missing)} of {len(ids)} episodes{extra}", len(missing)

    @contextmanager
    def writing(self, record: dict, repair: bool = False) -> Iterator[FolderRun]:
        """Hold the folder for one run: create it if needed, take its lock, check it against the config
        (``records.prepare_run_dir``: a truncated last row is repaired when ``repair``), append
        ``record`` to the manifest, and yield a ``FolderRun`` whose ``write`` appends rows.  On exit the
        run record is stamped with ``run.status`` (set it to ``"complete"`` when done; it stays
        ``"failed"`` otherwise) and the new-row count; a folder this run created and left empty is
        removed again.

        Raises:
            records.ResultsError: another run holds the folder, or it is bound to another config or
                corrupt (nothing is modified).
            OSError: the folder is not writable or the disk is full.
        """
        created = not self.directory.exists()
        self.directory.mkdir(parents=True, exist_ok=True)
        try:
            with records.results_lock(self.directory):
                csv_path = self.directory / records.CSV_NAME
                if csv_path.exists():  # rows that cannot be appended are refused before the manifest changes
                    records.RowWriter(csv_path).close()
                done = records.prepare_run_dir(self.directory, self.config, record, repair=repair)
                try:
                    writer = records.RowWriter(csv_path)
                except OSError:
                    records.finish_run(self.directory, "failed", 0)  # never a record left "running"
                    raise
                run = FolderRun(done, writer)
                try:
                    yield run
                finally:
                    run.writer.close()
                    try:
                        records.finish_run(self.directory, run.status, run.writer.n_written)
                    except OSError:
                        if run.status == "complete":
                            raise  # otherwise the error already on its way says more
        except BaseException:
            if created:
                self._remove_if_empty()
            raise

    def watch(self, record: dict):
        """A watcher process (``orphan_watch``) for the run ``record`` that ``writing`` is about to append:
        it stamps the record "failed" and says so in one line if this process is ended from outside
        before it could (a backend that can end it: Ray).  Start it before ``writing``, so there is no
        moment with a record and no watcher; ``orphan_watch.release`` it once nothing can end the
        process any more."""
        try:
            runs = (records.read_manifest(self.directory) or {}).get("runs") or []
        except records.ResultsError:  # a corrupt manifest: writing refuses it, so there is no record to watch
            runs = []
        return orphan_watch.watch(self.directory, len(runs), record["started"])

    def _remove_if_empty(self) -> None:
        """Undo the folder a failed first run created (only when nothing but the lock ended up in it)."""
        try:
            left = [p for p in self.directory.iterdir() if p.name != records.LOCK_NAME]
            if not left:
                (self.directory / records.LOCK_NAME).unlink(missing_ok=True)
                self.directory.rmdir()
        except OSError:
            pass


@dataclass
class FolderRun:
    """One run writing into a held ``ResultsFolder``: the ids already done before it, the row writer,
    and the status its run record gets (``"failed"`` unless the caller says otherwise)."""

    done: set[int]
    writer: records.RowWriter
    status: str = "failed"

    def write(self, row: dict) -> None:
        self.writer.write(row)

    @property
    def n_written(self) -> int:
        return self.writer.n_written


__all__ = ["FolderRun", "ResultsFolder"]
