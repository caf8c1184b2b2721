"""Loading a checkpoint runs no code from it, and every path to a checkpoint keeps
the other-env refusal.

A payload is a pickled object whose ``__reduce__`` touches a marker file.  Placed in model.zip (the
manifest's sha256 rewritten to match, as an attacker with write access to the folder would), it must
never run on ``run --checkpoint``, ``run --config checkpoint=`` or ``plot-episode``: a key the loader
supplies from code loads correctly, any other pickled key and a pickled tensor file are refused in one
line.  Each payload is first shown to run under SB3's own ``load`` / ``torch.load``, so the tests
prove something.  The checkpoint is the committed CIG-RL env1 ``short`` model.
"""

from __future__ import annotations

import base64
import hashlib
import io
import json
import shutil
import zipfile
from pathlib import Path

import cloudpickle
import pytest
import torch as th

from ste_bench.agents.common import checkpoint as ckpt
from ste_bench.agents.common.model_file import saved_data, serialized_keys
from ste_bench.cli import main
from ste_bench.envs import load_env

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = ROOT / "results" / "train" / "env1" / "cig_rl" / "short-seed0"
ENV2 = ROOT / "results" / "train" / "env2" / "cig_rl" / "short-seed0"
FAST = ["--env-set", "max_steps=3", "--env-set", "n_particles=200"]


class _Payload:
    """Unpickling it creates ``marker`` (a stand-in for any code)."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (Path(self.marker),))


def _serialized(obj) -> dict:
    return {":type:": "<class 'object'>", ":serialized:": base64.b64encode(cloudpickle.dumps(obj)).decode()}


def _tampered(root: Path, name: str, *, data: dict | None = None, member: tuple[str, bytes] | None = None) -> Path:
    """A copy of the committed checkpoint under ``root / name`` whose model.zip has ``data`` entries
    replaced or added (``data``) or one member's bytes replaced (``member``), the manifest's sha256
    rewritten to match."""
    assert (COMMITTED / ckpt.MODEL_NAME).is_file(), f"the committed checkpoint {COMMITTED} is missing"
    d = root / name
    d.mkdir()
    src = (COMMITTED / ckpt.MODEL_NAME).read_bytes()
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(src)) as zin, zipfile.ZipFile(out, "w") as zout:
        for info in zin.infolist():
            raw = zin.read(info.filename)
            if info.filename == "data" and data:
                raw = json.dumps({**json.loads(raw), **data}).encode()
            if member and info.filename == member[0]:
                raw = member[1]
            zout.writestr(info, raw)
    (d / ckpt.MODEL_NAME).write_bytes(out.getvalue())
    m = json.loads((COMMITTED / ckpt.MANIFEST_NAME).read_text())
    m["model_sha256"] = hashlib.sha256(out.getvalue()).hexdigest()
    (d / ckpt.MANIFEST_NAME).write_text(json.dumps(m))
    return d


def _sb3_deserialises(d: Path, key: str) -> None:
    """SB3's reading of model.zip's data (``save_util.json_to_data``, what its ``load`` calls) with every
    other pickled entry replaced, so that only ``key`` is unpickled."""
    from stable_baselines3.common.save_util import json_to_data

    text = zipfile.ZipFile(d / ckpt.MODEL_NAME).read("data").decode()
    json_to_data(text, custom_objects={k: None for k in serialized_keys(json.loads(text)) if k != key})


def _cli(args: list[str], capsys) -> tuple[int, str]:
    rc = main(args)
    return rc, capsys.readouterr().err.strip()


def _paths(d: Path, tmp_path: Path) -> dict[str, list[str]]:
    """The three CLI paths that load a checkpoint, on env1."""
    return {
        "run --checkpoint": ["run", "--agent", "cig_rl", "--env", "1", "--checkpoint", str(d), "--episodes", "1",
                             "--out", str(tmp_path / "R1"), "--no-progress", *FAST],
        "run --config checkpoint=": ["run", "--agent", "cig_rl", "--env", "1", "--config", f'checkpoint="{d}"',
                                     "--episodes", "1", "--out", str(tmp_path / "R2"), "--no-progress", *FAST],
        "plot-episode": ["plot-episode", "--agent", "cig_rl", "--env", "1", "--scenario", "0", "--checkpoint", str(d),
                         "--out", str(tmp_path / "episode.png"), *FAST],
    }


def test_a_pickled_entry_the_loader_does_not_supply_is_refused_on_every_path_and_never_runs(tmp_path, capsys):
    marker = tmp_path / "PWNED"
    d = _tampered(tmp_path, "extra_key", data={"_payload": _serialized(_Payload(marker))})
    _sb3_deserialises(d, "_payload")  # SB3's own load would run it: the payload is real
    assert marker.exists()
    marker.unlink()
    for what, args in _paths(d, tmp_path).items():
        rc, err = _cli(args, capsys)
        assert rc == 2, (what, err)
        assert len(err.splitlines()) == 1 and "'_payload'" in err and "pickled" in err and str(d) in err, (what, err)
        assert not marker.exists(), f"{what} ran code from the checkpoint"
    assert not (tmp_path / "R1").exists() and not (tmp_path / "R2").exists() and not (tmp_path / "episode.png").exists()


def test_a_payload_in_an_entry_the_loader_supplies_never_runs_and_the_model_loads_correctly(tmp_path, capsys):
    marker = tmp_path / "PWNED"
    d = _tampered(tmp_path, "spaces", data={key: _serialized(_Payload(marker)) for key in
                                            ("observation_space", "policy_class", "lr_schedule", "_last_obs")})
    data = saved_data((d / ckpt.MODEL_NAME).read_bytes(), d)
    assert {"observation_space", "policy_class", "lr_schedule", "_last_obs"} <= set(serialized_keys(data))
    _sb3_deserialises(d, "observation_space")  # SB3's own load would run it
    assert marker.exists()
    marker.unlink()
    for what, args in _paths(d, tmp_path).items():
        rc, err = _cli(args, capsys)
        assert rc == 0, (what, err)
        assert not marker.exists(), f"{what} ran code from the checkpoint"
    # The same rows as the untouched checkpoint's (the loaded model is the committed one).
    rc, err = _cli(["run", "--agent", "cig_rl", "--env", "1", "--checkpoint", str(COMMITTED), "--episodes", "1",
                    "--out", str(tmp_path / "CLEAN"), "--no-progress", *FAST], capsys)
    assert rc == 0, err
    from ste_bench.runner.episode import TIMING_COLUMNS
    from ste_bench.runner.records import load_results

    a = load_results(tmp_path / "R1" / "env1" / "cig_rl__short").drop(columns=list(TIMING_COLUMNS))
    b = load_results(tmp_path / "CLEAN" / "env1" / "cig_rl__short").drop(columns=list(TIMING_COLUMNS))
    assert a.equals(b)


def test_a_pickled_tensor_file_is_refused_in_one_line_and_never_runs(tmp_path, capsys):
    marker = tmp_path / "PWNED"
    buf = io.BytesIO()
    th.save({"log_ent_coef": _Payload(marker)}, buf)
    th.load(io.BytesIO(buf.getvalue()), weights_only=False)  # an unrestricted torch.load runs it
    assert marker.exists()
    marker.unlink()
    d = _tampered(tmp_path, "pth", member=("pytorch_variables.pth", buf.getvalue()))
    rc, err = _cli(_paths(d, tmp_path)["run --checkpoint"], capsys)
    assert rc == 2 and len(err.splitlines()) == 1 and "cannot be loaded" in err and "model.zip" in err, err
    assert not marker.exists()


def test_a_model_whose_spaces_are_not_the_configs_is_refused_naming_the_field(tmp_path):
    from ste_bench.agents.cig_rl import CIGRL

    data = json.loads(zipfile.ZipFile(COMMITTED / ckpt.MODEL_NAME).read("data"))
    obs = {**data["observation_space"], "_shape": [7]}
    d = _tampered(tmp_path, "shape", data={"observation_space": obs})
    with pytest.raises(ckpt.CheckpointError, match=r"model's inputs have shape \[7\] but the config makes \[26\]"):
        CIGRL(checkpoint=d)
    d = _tampered(tmp_path, "steps", data={"num_timesteps": 5})
    with pytest.raises(ckpt.CheckpointError, match="num_timesteps 5 is not its manifest's env_steps"):
        CIGRL(checkpoint=d)


def test_every_pickled_entry_of_the_committed_checkpoints_is_supplied_from_code():
    """The loader never meets a pickled entry it must refuse in a committed checkpoint (each agent's)."""
    from ste_bench.registry import planner_class

    agents = {}
    for model in sorted((ROOT / "results" / "train").glob("*/*/*/model.zip")):
        m = json.loads((model.parent / ckpt.MANIFEST_NAME).read_text())
        agents.setdefault(m["agent"], model.parent)
    assert {"cig_rl", "mvg_rddpg", "pc_dqn", "aid_rl", "gmm_ig_rl", "agdc"} <= set(agents)
    for agent, folder in agents.items():
        planner = planner_class(agent)(checkpoint=folder)
        keys = serialized_keys(saved_data((folder / ckpt.MODEL_NAME).read_bytes(), folder))
        assert set(keys) <= set(planner.checkpoint_objects()), agent
        assert planner.policy is not None


# ----------------------------------------------------------------------------- the other-env refusal

def test_config_checkpoint_of_another_envs_model_is_refused_like_checkpoint(tmp_path, capsys):
    assert (ENV2 / ckpt.MODEL_NAME).is_file(), f"the committed checkpoint {ENV2} is missing"
    for args in (["run", "--agent", "cig_rl", "--env", "1", "--config", f'checkpoint="{ENV2}"', "--episodes", "1",
                  "--out", str(tmp_path / "R"), "--no-progress"],
                 ["plot-episode", "--agent", "cig_rl", "--env", "1", "--scenario", "0", "--config",
                  f'checkpoint="{ENV2}"', "--out", str(tmp_path / "e.png")]):
        rc, err = _cli(args, capsys)
        assert rc == 2 and len(err.splitlines()) == 1, err
        assert "trained on env2, not env1" in err and "--allow-other-env" in err, err
    assert not (tmp_path / "R").exists() and not (tmp_path / "e.png").exists()


PC_DQN_ENV1 = ROOT / "results" / "train" / "env1" / "pc_dqn" / "short-seed0"


def _trained_on_another_env1(tmp_path: Path) -> Path:
    """A copy of a committed env1 training whose manifest says it trained on an env file named env1 with
    a ``[mismatch]`` table (the model itself unchanged)."""
    d = tmp_path / "train" / "env1" / "pc_dqn" / "short-seed0"
    shutil.copytree(PC_DQN_ENV1, d)
    m = json.loads((d / ckpt.MANIFEST_NAME).read_text())
    m["env"]["spec"]["mismatch_V"] = 0.5
    (d / ckpt.MANIFEST_NAME).write_text(json.dumps(m))
    return d


def test_the_committed_trainings_agree_with_the_env_their_name_loads():
    from ste_bench.agents.common.binding import trained_env_difference

    manifests = [json.loads(p.read_text()) for p in (ROOT / "results" / "train").glob("*/*/*/manifest.json")]
    assert len(manifests) > 50
    assert {m["agent"]: trained_env_difference(m, load_env(m["env"]["name"])) for m in manifests
            if trained_env_difference(m, load_env(m["env"]["name"])) is not None} == {}


def test_a_model_trained_on_another_env_of_the_same_name_is_refused_by_run_plot_and_audit(tmp_path, capsys):
    d = _trained_on_another_env1(tmp_path)
    for args in (["run", "--agent", "pc_dqn", "--env", "1", "--checkpoint", str(d), "--episodes", "1",
                  "--out", str(tmp_path / "R"), "--no-progress", *FAST],
                 ["plot-episode", "--agent", "pc_dqn", "--env", "1", "--scenario", "0", "--checkpoint", str(d),
                  "--out", str(tmp_path / "e.png")],
                 ["audit", "--agent", "pc_dqn", "--env", "1", "--checkpoint", str(d), "--episodes", "2",
                  "--no-progress"]):
        rc, err = _cli(args, capsys)
        assert rc == 2 and len(err.splitlines()) == 1, (args[0], err)
        assert "was trained on another env1 than this one (mismatch_V: trained 0.5, here 0.0)" in err, err
        assert "--allow-other-env" in err
    assert not (tmp_path / "R").exists() and not (tmp_path / "e.png").exists()


def test_an_explicit_override_is_not_compared_and_allow_other_env_names_the_fingerprint(tmp_path):
    from ste_bench.agents.common.binding import bind_checkpoint

    d = _trained_on_another_env1(tmp_path)
    env1 = load_env("env1")
    with pytest.raises(ckpt.CheckpointError, match="trained on another env1"):
        bind_checkpoint(d, "env1", eval_env=env1)
    assert bind_checkpoint(d, "env1", eval_env=env1.replace(mismatch_V=0.5)).label == "short"  # the env it trained on
    other_level = env1.replace(mismatch_V=0.2)
    assert bind_checkpoint(d, "env1", eval_env=other_level, explicit=frozenset({"mismatch_V"})).label == "short"
    fp = json.loads((d / ckpt.MANIFEST_NAME).read_text())["env"]["fingerprint"]
    assert bind_checkpoint(d, "env1", allow_other_env=True, eval_env=env1).label == f"short-trained_env1_{fp}"


def test_resuming_a_training_loads_its_model_through_the_same_safe_loader(tmp_path):
    """A resumed training's model.zip goes through ``model_file.load_model`` too: a pickled key it does
    not supply is refused, naming the file and the key, before the folder changes."""
    from ste_bench.agents.cig_rl import CIGRL
    from ste_bench.agents.common.binding import training_binding
    from ste_bench.agents.common.profiles import get_profile
    from ste_bench.agents.common.training import train
    from ste_bench.envs import load_env

    marker = tmp_path / "PWNED"
    src = _tampered(tmp_path, "src", data={"_payload": _serialized(_Payload(marker))})
    d = tmp_path / "out" / "train" / "env1" / "cig_rl" / "short-seed0"
    d.parent.mkdir(parents=True)
    shutil.copytree(src, d)
    m = json.loads((d / ckpt.MANIFEST_NAME).read_text())
    # Bound to today's default (the committed folder predates the training protocol), so train resumes it.
    today = training_binding(CIGRL(), load_env("env1"), get_profile("short"), 0)
    (d / ckpt.MANIFEST_NAME).write_text(json.dumps({**m, **today, "status": "running"}))
    (d / ckpt.LOG_NAME).write_text((COMMITTED / ckpt.LOG_NAME).read_text())
    before = {p.name: p.read_bytes() for p in d.iterdir()}
    with pytest.raises(ckpt.CheckpointError, match="its saved entry '_payload' is pickled Python"):
        train(CIGRL(), load_env("env1"), get_profile("short"), seed=0, out_root=tmp_path / "out", progress=False)
    assert not marker.exists()
    assert {p.name: p.read_bytes() for p in d.iterdir() if p.name != ".ste-bench.lock"} == before
