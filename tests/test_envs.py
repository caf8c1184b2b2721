"""Env presets: Table I values, aliases, validation and custom TOML files."""

import math

import pytest

from ste_bench.envs import PRESETS, load_env, resolve_env_name


def test_aliases_name_the_same_preset():
    assert resolve_env_name("2") == "env2"
    assert resolve_env_name("env2") == "env2"
    assert resolve_env_name("1") == "env1"
    assert load_env("2") == load_env("env2")


@pytest.mark.parametrize("name", ["3", "env9", "", "infotaxis"])
def test_unknown_env_is_one_clear_error(name):
    with pytest.raises(ValueError, match="unknown env"):
        load_env(name)


def test_table_one_values():
    e1, e2 = load_env("env1"), load_env("env2")
    for e in (e1, e2):
        assert e.area == (0.0, 60.0, 0.0, 60.0)
        assert e.q_range == (500.0, 3000.0)
        assert e.tau_range == (100.0, 1500.0)
        assert e.D_range == (1.0, 15.0)
        assert e.V_range == (0.0, 5.0)
        assert e.chi_deg_range == (0.0, 360.0)
        assert e.step_length == 2.0 and e.max_steps == 300
        assert e.success_radius == 1.0 and e.train_success_radius == 3.0
        assert e.n_particles == 2000
    assert (e1.sigma_env, e1.beta) == (0.4, 0.25)
    assert (e2.sigma_env, e2.beta) == (0.5, 0.4)


def test_real_world_layouts_of_section_six():
    a, b = load_env("real_a"), load_env("real_b")
    for e in (a, b):
        assert e.area == (0.0, 8.0, 0.0, 8.0)
        assert e.start == (0.0, 0.0)
        assert e.step_length == 0.5 and e.success_radius == 0.5
    assert a.source == (4.0, 8.0)
    assert b.source == (8.0, 4.0)
    # A releases toward -y: chi around 0.  B releases 45 deg up-left (-x, +y): downwind direction
    # (sin chi, -cos chi) must point there, which is chi = 225 deg.
    assert sum(a.chi_deg_range) / 2 == 0.0
    chi = math.radians(sum(b.chi_deg_range) / 2)
    assert math.isclose(math.sin(chi), -math.sqrt(0.5)) and math.isclose(-math.cos(chi), math.sqrt(0.5))


def test_every_preset_loads_and_has_a_stable_fingerprint():
    for name in PRESETS:
        e = load_env(name)
        assert e.fingerprint() == load_env(name).fingerprint()
    assert load_env("env1").fingerprint() != load_env("env2").fingerprint()


@pytest.mark.parametrize(
    "change, message",
    [
        ({"D_range": (-1.0, 15.0)}, "D and tau"),
        ({"step_length": 0.0}, "step_length"),
        ({"sigma_env": -0.1}, "sigma_env"),
        ({"convergence_metric": "furlongs"}, "convergence_metric"),
        ({"start": (100.0, 0.0)}, "outside the area"),
        ({"n_particles": 1}, "n_particles"),
    ],
)
def test_nonsense_parameters_are_refused(change, message):
    with pytest.raises(ValueError, match=message):
        load_env("env1").replace(**change)


def test_custom_toml_file(tmp_path):
    from importlib import resources

    text = resources.files("ste_bench.envs").joinpath("env1.toml").read_text()
    path = tmp_path / "mine.toml"
    custom = text.replace('name = "env1"', 'name = "mine"').replace("sigma_env = 0.4", "sigma_env = 0.3")
    path.write_text(custom)
    env = load_env(str(path))
    assert env.name == "mine" and env.sigma_env == 0.3
    broken = tmp_path / "broken.toml"
    broken.write_text(text.replace("[sensor]", "[sensr]"))
    with pytest.raises(ValueError, match="missing key"):
        load_env(str(broken))
    with pytest.raises(ValueError, match="does not exist"):
        load_env(str(tmp_path / "nope.toml"))
