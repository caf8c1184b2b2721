"""The "best on validation" reading of a learned row: each seed's best point of its validation curve
(``curve.csv``), found among the results folders, or nothing when a seed's curve is missing."""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd

from ste_bench.report.results_catalog import scan
from ste_bench.report.table_layouts import Builder

RESULTS = Path(__file__).resolve().parents[1] / "results"
TRAIN = "train/env1/pc_dqn__info_obs"
LEAVES = ("pc_dqn__info_obs-short", "pc_dqn__info_obs-short-step50000", "pc_dqn__info_obs-short-seed1",
          "pc_dqn__info_obs-short-seed1-step50000")


def _root(tmp_path: Path, curves: dict[str, str | None]) -> Path:
    """A results root with the committed folders of LEAVES and, per training folder, its curve.csv
    (the committed one, a given text, or none)."""
    for leaf in LEAVES:
        shutil.copytree(RESULTS / "env1" / leaf, tmp_path / "env1" / leaf)
    for folder, text in curves.items():
        (tmp_path / TRAIN / folder).mkdir(parents=True)
        if text is not None:
            (tmp_path / TRAIN / folder / "curve.csv").write_text(text)
    return tmp_path


def _committed(folder: str) -> str:
    return (RESULTS / TRAIN / folder / "curve.csv").read_text()


def _best(root: Path) -> list[str]:
    bld = Builder(scan(root, ("env1",)), {})
    group = bld.variant_groups("default", ("env1",), "pc_dqn", "info_obs")["env1"]
    assert [f.leaf for f in group] == ["pc_dqn__info_obs-short", "pc_dqn__info_obs-short-seed1"]
    return [f.leaf for f in bld.best_on_validation("default", group)]


def test_each_seed_takes_the_snapshot_its_curve_marks_best(tmp_path):
    root = _root(tmp_path, {"short-seed0": _committed("short-seed0"), "short-seed1": _committed("short-seed1")})
    assert _best(root) == ["pc_dqn__info_obs-short-step50000", "pc_dqn__info_obs-short-seed1-step50000"]


def test_a_curve_whose_best_point_is_the_final_model_takes_the_final_folder(tmp_path):
    curve = pd.read_csv(RESULTS / TRAIN / "short-seed1" / "curve.csv")
    curve["best"] = curve["final"]
    root = _root(tmp_path, {"short-seed0": _committed("short-seed0"), "short-seed1": curve.to_csv(index=False)})
    assert _best(root) == ["pc_dqn__info_obs-short-step50000", "pc_dqn__info_obs-short-seed1"]


def test_a_seed_without_a_scored_curve_gives_no_reading(tmp_path):
    assert _best(_root(tmp_path, {"short-seed0": _committed("short-seed0"), "short-seed1": None})) == []
    assert _best(_root(tmp_path / "b", {"short-seed0": _committed("short-seed0"), "short-seed1": "env_steps\n"})) == []
