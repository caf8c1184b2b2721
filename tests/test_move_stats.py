"""The fraction of reversing moves (report/move_stats.py): counted on hand-made paths, zero-length moves
dropped, and the file read back as written or refused in one line."""

from __future__ import annotations

import numpy as np
import pytest

from ste_bench.report.move_stats import MoveStats, read_move_stats, reversal_counts, write_move_stats


def test_a_shuttle_reverses_every_move_and_a_straight_line_none():
    shuttle = np.array([[0, 0], [2, 0], [0, 0], [2, 0], [0, 0]], float)
    assert reversal_counts(shuttle) == (3, 3)
    line = np.array([[0, 0], [2, 0], [4, 0], [6, 0]], float)
    assert reversal_counts(line) == (0, 2)


def test_the_threshold_is_150_degrees_and_zero_length_moves_pair_with_nothing():
    def turn(deg):
        a = np.radians(deg)
        return np.array([[0, 0], [2, 0], [2 + 2 * np.cos(a), 2 * np.sin(a)]])

    assert reversal_counts(turn(149.0)) == (0, 1)
    assert reversal_counts(turn(151.0)) == (1, 1)
    clipped = np.array([[0, 0], [2, 0], [2, 0], [0, 0]], float)  # a clipped move of 0 m between them
    assert reversal_counts(clipped) == (1, 1)
    assert reversal_counts(np.zeros((1, 2))) == (0, 0)


def test_the_file_round_trips_and_a_bad_file_is_one_line(tmp_path):
    stats = {"env1/x": MoveStats("env1/x", "ab" * 32, (0, 5), (10, 20), (1, 2))}
    write_move_stats(tmp_path, stats)
    assert read_move_stats(tmp_path) == stats and stats["env1/x"].fraction == pytest.approx(0.1)
    assert read_move_stats(tmp_path / "none") == {}
    (tmp_path / "move_stats.csv").write_text("folder,csv_sha256,scenario_ids,pairs,reversals\nenv1/x,ab,0 1,3,1\n")
    with pytest.raises(ValueError, match=r"move_stats.csv:2: a line that does not parse") as info:
        read_move_stats(tmp_path)
    assert "\n" not in str(info.value)
    (tmp_path / "move_stats.csv").write_text("a,b\n")
    with pytest.raises(ValueError, match="rerun scripts/move_stats.py"):
        read_move_stats(tmp_path)
