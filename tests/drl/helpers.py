"""Helpers of the learned-planner tests: a trained planner's contract and save/load round trip, an
interrupted training, a tampered copy of a training folder, and the check that ``ste-bench run``
refuses a checkpoint in one line with nothing written.

Shared so that each agent's test file says what it checks of its agent, not how the checks are made.
Importable without torch.
"""

from __future__ import annotations

import json
from pathlib import Path

from ste_bench import check_planner
from ste_bench.agents.common import checkpoint as ckpt
from ste_bench.checker import run_probe_headings
from ste_bench.cli import main


def assert_contract_and_round_trip(planner, trained: Path, tmp_path: Path) -> list:
    """``planner``, loaded from the training folder ``trained``, passes the planner contract; a copy it
    saves (``tmp_path / "copy"``) and ``load(trained)`` have its config, and the copy probes the same
    headings.  Returns the headings of five probe steps (for the agent's own checks of them)."""
    check_planner(planner)
    headings = run_probe_headings(planner, n_steps=5)
    cls = type(planner)
    planner.save(tmp_path / "copy")
    again = cls(checkpoint=tmp_path / "copy")
    assert again.config() == planner.config() and cls.load(trained).config() == planner.config()
    assert run_probe_headings(again, n_steps=5) == headings
    return headings


class Interrupted(Exception):
    """Raised by a training env of ``interrupt_after``: the stand-in for a killed training."""


def interrupt_after(planner, n_steps: int) -> None:
    """Make each training env of ``planner`` (``planner.make_env``) raise ``Interrupted`` on its step
    ``n_steps + 1``, so a training stops between two checkpoints, as a killed one would."""
    make_env = planner.make_env

    def interrupting_env(spec, seed):
        env = make_env(spec, seed)
        step, calls = env.step, {"n": 0}

        def step_then_fail(action):
            calls["n"] += 1
            if calls["n"] > n_steps:
                raise Interrupted(f"stand-in kill at training env step {calls['n']}")
            return step(action)

        env.step = step_then_fail
        return env

    planner.make_env = interrupting_env


def copy_checkpoint(trained: Path, root: Path, name: str, **manifest) -> str:
    """The training folder ``trained`` copied to ``root / name`` (model and manifest), the manifest's
    top-level keys replaced by ``manifest`` (``agent="pc_dqn"``: another agent's); the folder as
    ``--checkpoint`` takes it."""
    d = root / name
    d.mkdir()
    (d / ckpt.MODEL_NAME).write_bytes((trained / ckpt.MODEL_NAME).read_bytes())
    m = json.loads((trained / ckpt.MANIFEST_NAME).read_text())
    (d / ckpt.MANIFEST_NAME).write_text(json.dumps({**m, **manifest}))
    return str(d)


def files_under(root: Path) -> dict[Path, bytes]:
    """Every file under ``root`` and its bytes (to check that nothing was written or overwritten)."""
    return {p: p.read_bytes() for p in root.rglob("*") if p.is_file()}


def assert_run_refuses(agent: str, root: Path, cases: list[tuple[str, str]], capsys) -> None:
    """``ste-bench run --agent <agent> --env 1`` on each ``(checkpoint, needle)`` of ``cases`` exits 2
    with one line on stderr that contains ``needle``, writes no results (``root / "R"``) and changes
    no file under ``root``."""
    before = files_under(root)
    for path, needle in cases:
        assert main(["run", "--agent", agent, "--env", "1", "--checkpoint", path, "--episodes", "1",
                     "--out", str(root / "R"), "--no-progress"]) == 2
        err = capsys.readouterr().err.strip()
        assert needle in err and len(err.splitlines()) == 1
    assert not (root / "R").exists()
    assert files_under(root) == before, "nothing was overwritten"
