"""Training curves from a training log: rolling means and clear errors (no torch needed)."""

import numpy as np
import pandas as pd
import pytest

from ste_bench.report.training_curves import load_training_log, plot_training_curves, rolling_curves

COLS = ("episode,env_steps,grad_steps,wall_s,scenario_id,return_e,length,success,reason,error_m,r_a_mean,"
        "fwd_loss,inv_loss,ent_coef")


def _log(tmp_path, rows):
    p = tmp_path / "train_log.csv"
    p.write_text(COLS + "\n" + "".join(
        f"{i + 1},{10 * (i + 1)},0,1.0,{i},{ret},10,{s},converged,0.5,{ra},{ra},0.3,1\n"
        for i, (ret, s, ra) in enumerate(rows)))
    return p


def test_rolling_success_rate_and_reward(tmp_path):
    p = _log(tmp_path, [(-1.0, 0, "nan"), (1.0, 1, 0.4), (3.0, 1, 0.2), (5.0, 0, 0.1)])
    c = rolling_curves(load_training_log(tmp_path), window=2)
    np.testing.assert_allclose(c["success_rate"], [0.0, 0.5, 1.0, 0.5])
    np.testing.assert_allclose(c["return_e"], [-1.0, 0.0, 2.0, 4.0])
    assert np.isnan(c["r_a"][0]) and c["r_a"][3] == pytest.approx(0.15)
    out = plot_training_curves({"a": pd.read_csv(p)}, tmp_path / "fig.png", window=2)
    assert out.stat().st_size > 1000


def test_bad_logs_are_refused(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_training_log(tmp_path / "none")
    (tmp_path / "train_log.csv").write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="not a ste-bench training log"):
        load_training_log(tmp_path)
    with pytest.raises(ValueError, match="window"):
        rolling_curves(pd.DataFrame({"episode": [1], "env_steps": [1], "success": [1], "return_e": [0.0],
                                     "r_a_mean": [0.0], "length": [1]}), window=0)
