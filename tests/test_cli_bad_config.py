"""Bad config and bad planners: each case is the real CLI in a subprocess, and must give exit 2
(or 1 where a planner's own code failed), ONE ``ste-bench: error:`` line naming the input, no traceback,
and leave every file on disk as it was (a results folder made beforehand is snapshotted around it).

The subprocesses run concurrently (a module fixture, 4 threads); each case has its own folder holding a
copy of the same results, so a case that wrote anything is caught by its own snapshot.  Each subprocess
costs ~0.4 s of CPU, so this file holds one case per kind of bad option; their variants (other fields, other
TOML keys, abstract classes, missing dependencies, other config types) are unit tests in test_envs.py
and test_registry.py.
"""

from __future__ import annotations

import os
import shutil
from concurrent.futures import ThreadPoolExecutor

import pytest

from tests.cli_harness import ROOT, TINY_TOML, run_cli, snapshot

#: User modules for the path-loading cases, written into mods/ (on PYTHONPATH, no bytecode written).
MODULES = {
    "raises_at_import.py": "raise ZeroDivisionError('broken at import')\n",
    "bad_syntax.py": "from ste_bench import Planner\n\nclass P(Planner)\n    name = 'p'\n",
    "bad_planners.py": '''\
import math
from ste_bench import Planner


class InitRaises(Planner):
    name = "init_raises"

    def __init__(self):
        raise RuntimeError("boom")

    def act(self, obs):
        return math.pi


class EscapeName(Planner):
    name = "../../escape"

    def act(self, obs):
        return math.pi


class EmptyName(EscapeName):
    name = ""


class NotAPlanner:
    name = "not_a_planner"
''',
}

GO_WEST = "tests.planners_for_tests:GoWest"
RUN = ["run", "--no-progress", "--out", "R", "--episodes", "2"]
TINY = ["--env", "tiny.toml", "--seed", "0"]


def _toml(old: str, new: str) -> str:
    assert old in TINY_TOML
    return TINY_TOML.replace(old, new, 1)


#: id -> (args after `ste-bench`, extra files {name: text or bytes}, exit code, words the line must hold)
CASES: dict[str, tuple[list[str], dict, int | tuple[int, ...], tuple[str, ...]]] = {
    # --env-set: types and ranges
    "env_set_n_particles_abc": ([*RUN, "--agent", GO_WEST, *TINY, "--env-set", "n_particles=abc"], {}, 2,
                                ("--env-set n_particles=abc", "must be an integer")),
    "env_set_n_particles_2.5": ([*RUN, "--agent", GO_WEST, *TINY, "--env-set", "n_particles=2.5"], {}, 2,
                                ("--env-set n_particles=2.5", "must be an integer >= 2")),
    "env_set_sigma_string": ([*RUN, "--agent", GO_WEST, *TINY, "--env-set", 'sigma_env="0.4"'], {}, 2,
                             ('--env-set sigma_env="0.4"', "must be a finite number > 0", "without quotes")),
    "env_set_x_range_short": ([*RUN, "--agent", GO_WEST, *TINY, "--env-set", "x_range=[0.0]"], {}, 2,
                              ("--env-set x_range=[0.0]", "[low, high] pair of finite numbers")),
    "env_set_D_range_nan": ([*RUN, "--agent", GO_WEST, *TINY, "--env-set", "D_range=[nan,5]"], {}, 2,
                            ("--env-set D_range=[nan,5]", "finite numbers")),
    "env_set_threshold_inf": ([*RUN, "--agent", GO_WEST, *TINY, "--env-set", "convergence_threshold=inf"], {}, 2,
                              ("--env-set convergence_threshold=inf", "finite number > 0")),
    "env_set_metric": ([*RUN, "--agent", GO_WEST, *TINY, "--env-set", "convergence_metric=furlongs"], {}, 2,
                       ("--env-set convergence_metric=furlongs", "position_std_m, normalised_std")),
    "env_set_start_outside": ([*RUN, "--agent", GO_WEST, *TINY, "--env-set", "start=[100, 0]"], {}, 2,
                              ("--env-set start=[100, 0]", "inside the area")),
    # env TOML files
    "toml_max_steps_2.5": ([*RUN, "--agent", GO_WEST, "--env", "bad.toml", "--seed", "0"],
                           {"bad.toml": _toml("max_steps = 8", "max_steps = 2.5")}, 2,
                           ("bad.toml", "[episode] max_steps = 2.5", "must be an integer")),
    "toml_name_escape": ([*RUN, "--agent", GO_WEST, "--env", "bad.toml", "--seed", "0"],
                         {"bad.toml": _toml('name = "tiny"', 'name = "../../escape"')}, 2,
                         ("env name '../../escape'", "bad.toml", "not a safe name")),
    "toml_name_empty": ([*RUN, "--agent", GO_WEST, "--env", "bad.toml", "--seed", "0"],
                        {"bad.toml": _toml('name = "tiny"', 'name = ""')}, 2,
                        ("env name ''", "bad.toml", "not a safe name")),
    "toml_table_wrong_type": ([*RUN, "--agent", GO_WEST, "--env", "bad.toml", "--seed", "0"],
                              {"bad.toml": _toml("[area]\nx = [0.0, 20.0]\ny = [0.0, 20.0]\n", "area = 5\n")}, 2,
                              ("bad.toml", "`area` must be a table")),
    "toml_binary": ([*RUN, "--agent", GO_WEST, "--env", "bad.toml", "--seed", "0"],
                    {"bad.toml": b"\x89PNG\r\n\x1a\n\x00\xff\xfe\xfd"}, 2, ("bad.toml", "is not UTF-8 text")),
    "toml_missing_file": ([*RUN, "--agent", GO_WEST, "--env", "nowhere.toml", "--seed", "0"], {}, 2,
                          ("nowhere.toml", "does not exist")),
    "toml_directory": ([*RUN, "--agent", GO_WEST, "--env", "folder.toml", "--seed", "0"], {"folder.toml/": None}, 2,
                       ("folder.toml", "is a directory")),
    # --agent paths and user code
    "agent_colon": ([*RUN, "--agent", ":", *TINY], {}, 2, ("planner ':'", "no module name", "package.module:Class")),
    "agent_no_class": ([*RUN, "--agent", "mod:", *TINY], {}, 2, ("planner 'mod:'", "no class name")),
    "agent_no_module": ([*RUN, "--agent", ":Cls", *TINY], {}, 2, ("planner ':Cls'", "no module name")),
    "agent_raises_at_import": ([*RUN, "--agent", "raises_at_import:P", *TINY], {}, (1, 2),
                               ("planner raises_at_import:P: module raises_at_import failed to import",
                                "ZeroDivisionError: broken at import", "--debug")),
    "agent_syntax_error": ([*RUN, "--agent", "bad_syntax:P", *TINY], {}, (1, 2),
                           ("planner bad_syntax:P: module bad_syntax failed to import", "SyntaxError", "line 3")),
    "agent_init_raises": ([*RUN, "--agent", "bad_planners:InitRaises", *TINY], {}, (1, 2),
                          ("planner bad_planners:InitRaises failed in __init__: RuntimeError: boom; fix the planner",)),
    "agent_name_escape": ([*RUN, "--agent", "bad_planners:EscapeName", *TINY], {}, (1, 2),
                          ("planner name '../../escape'", "bad_planners:EscapeName", "not a safe name")),
    "agent_name_empty": ([*RUN, "--agent", "bad_planners:EmptyName", *TINY], {}, (1, 2),
                         ("planner name ''", "bad_planners:EmptyName", "not a safe name")),
    "agent_not_a_planner": ([*RUN, "--agent", "bad_planners:NotAPlanner", *TINY], {}, 2,
                            ("bad_planners:NotAPlanner is not a subclass of ste_bench.Planner",)),
    # --config values checked against the planner's config dataclass
    "config_n_headings_abc": ([*RUN, "--agent", "infotaxis", *TINY, "--config", "n_headings=abc"], {}, 2,
                              ("--config n_headings:", "'abc'", "must be an integer")),
    "config_n_headings_nan": ([*RUN, "--agent", "infotaxis", *TINY, "--config", "n_headings=nan"], {}, 2,
                              ("--config n_headings:", "nan", "must be an integer")),
}

#: With --debug, a user-code failure shows the planner's own traceback (the cause is chained), then the line.
DEBUG_CASES = {
    "debug_init_raises": (["--debug", *RUN, "--agent", "bad_planners:InitRaises", *TINY], {}, 2,
                          ('raise RuntimeError("boom")', "bad_planners.py")),
}


def _prepare(case_dir, template, files) -> None:
    shutil.copytree(template, case_dir)
    for name, content in files.items():
        path = case_dir / name
        if content is None:
            path.mkdir()
        elif isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content)


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    """Run every case once: {case id: (result, snapshot before, snapshot after)}."""
    base = tmp_path_factory.mktemp("bad_config")
    mods = base / "mods"
    mods.mkdir()
    for name, text in MODULES.items():
        (mods / name).write_text(text)
    env = {"PYTHONPATH": os.pathsep.join([str(ROOT), str(mods)]), "PYTHONDONTWRITEBYTECODE": "1",
           "NUMBA_NUM_THREADS": "1"}
    template = base / "template"
    template.mkdir()
    (template / "tiny.toml").write_text(TINY_TOML)
    made = run_cli(["run", "--agent", GO_WEST, *TINY, "--episodes", "2", "--no-progress", "--out", "R"],
                   template, env=env)
    assert made.rc == 0, made.err
    assert (template / "R" / "tiny" / "go_west" / "episodes.csv").is_file()

    def one(case_id):
        args, files, _, _ = {**CASES, **DEBUG_CASES}[case_id]
        case_dir = base / "cases" / case_id
        _prepare(case_dir, template, files)
        before = snapshot(case_dir)
        result = run_cli(args, case_dir, env=env, timeout=120)
        return case_id, (result, before, snapshot(case_dir))

    with ThreadPoolExecutor(4) as pool:
        return dict(pool.map(one, [*CASES, *DEBUG_CASES]))


@pytest.mark.parametrize("case_id", list(CASES))
def test_bad_input_is_one_line_and_touches_nothing(outcomes, case_id):
    _, _, code, words = CASES[case_id]
    result, before, after = outcomes[case_id]
    lines = [ln for ln in result.err.strip().splitlines() if ln.strip()]
    assert "Traceback" not in result.err, result.err
    assert len(lines) == 1 and lines[0].startswith("ste-bench: error: "), result.err
    for word in words:
        assert word in lines[0], f"{word!r} not in {lines[0]!r}"
    assert result.rc in (code if isinstance(code, tuple) else (code,)), (result.rc, result.err)
    assert after == before, "the failed command changed files on disk"
    assert any(k.startswith("R/") for k in before), "the results made beforehand must be there"


@pytest.mark.parametrize("case_id", list(DEBUG_CASES))
def test_debug_shows_the_planner_code_that_failed(outcomes, case_id):
    _, _, _, words = DEBUG_CASES[case_id]
    result, before, after = outcomes[case_id]
    assert result.rc != 0 and "Traceback" in result.err
    for word in words:
        assert word in result.err, result.err
    assert result.err.strip().splitlines()[-1].startswith("ste-bench: error: ")
    assert after == before
