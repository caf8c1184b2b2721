"""Env presets: Table I values, aliases, validation and custom TOML files."""

import math

import numpy as np
import pytest

from ste_bench.envs import PRESETS, EnvSpecError, load_env, resolve_env_name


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
        ({"D_range": (-1.0, 15.0)}, "D_range"),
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


#: The committed results (results/**/manifest.json) are bound to these: a change here orphans them.
#: real_a and real_b: version 2, with the calibrated model mismatch.
COMMITTED_FINGERPRINTS = {"env1": "bd0e446289a8a990", "env2": "57ae34db68c5d5d2",
                          "real_a": "f1cf5300f007ec24", "real_b": "a454584bd6075475"}


def test_preset_fingerprints_are_the_committed_ones():
    for name, fp in COMMITTED_FINGERPRINTS.items():
        assert load_env(name).fingerprint() == fp
    # The calibration runs (--env-set convergence_metric=normalised_std) too.
    assert load_env("env1").replace(convergence_metric="normalised_std").fingerprint() == "b13d4a7112a06d46"
    assert load_env("env2").replace(convergence_metric="normalised_std").fingerprint() == "e9a9431ba07f426c"


@pytest.mark.parametrize(
    "field, value, expected",
    [
        ("n_particles", 2.5, "must be an integer >= 2"),
        ("n_particles", 2000.0, "must be an integer >= 2"),  # integral floats are refused too
        ("n_particles", "abc", "must be an integer"),
        ("n_particles", True, "must be an integer"),
        ("max_steps", 2.5, "must be an integer >= 1"),
        ("max_steps", 0, "must be an integer >= 1"),
        ("version", 0, "must be an integer >= 1"),
        ("sigma_env", "0.4", "must be a finite number > 0"),
        ("sigma_env", True, "must be a finite number > 0"),
        ("sigma_env", math.nan, "must be a finite number > 0"),
        ("beta", -0.1, "must be a finite number >= 0"),
        ("beta", math.inf, "must be a finite number >= 0"),
        ("step_length", math.inf, "must be a finite number > 0"),
        ("success_radius", 0.0, "must be a finite number > 0"),
        ("train_success_radius", math.nan, "must be a finite number > 0"),
        ("convergence_threshold", math.inf, "must be a finite number > 0"),
        ("convergence_threshold", 0.0, "must be a finite number > 0"),
        ("convergence_threshold", -1.0, "must be a finite number > 0"),
        ("x_range", (0.0,), "[low, high] pair of finite numbers with low < high"),
        ("x_range", (0.0, 60.0, 1.0), "[low, high] pair"),
        ("x_range", (5.0, 5.0), "low < high"),
        ("x_range", (0.0, math.inf), "[low, high] pair"),
        ("x_range", "0,60", "[low, high] pair"),
        ("D_range", (math.nan, 5.0), "[low, high] pair of finite numbers"),
        ("D_range", (0.0, 5.0), "low > 0"),
        ("tau_range", (10.0, 5.0), "low <= high"),
        ("V_range", (-1.0, 5.0), "low >= 0"),
        ("q_range", ("1", "2"), "[low, high] pair"),
        ("q_prior", (1.0, 1.0), "low < high"),
        ("chi_deg_range", (0.0, math.nan), "[low, high] pair"),
        ("convergence_metric", "furlongs", "must be one of position_std_m, normalised_std"),
        ("convergence_metric", 3, "must be one of"),
        ("start", (100.0, 0.0), "outside the area"),
        ("start", (math.nan, 0.0), "outside the area"),
        ("start", (1.0,), "(x, y) pair of finite numbers inside the area"),
        ("source", "here", "(x, y) pair"),
        ("description", 5, "must be a string"),
    ],
)
def test_every_field_is_type_and_range_checked(field, value, expected):
    with pytest.raises(EnvSpecError, match=f"^env 'env1': {field} = ") as info:
        load_env("env1").replace(**{field: value})
    err = info.value
    assert err.field == field and expected in err.expected
    msg = str(err)
    assert msg.startswith(f"env 'env1': {field} = ") and expected in msg and "\n" not in msg


@pytest.mark.parametrize("name", ["../../escape", "", "a/b", "..", ".hidden", 5])
def test_unsafe_env_names_are_refused(name):
    with pytest.raises(ValueError, match="env name .* is not a safe name"):
        load_env("env1").replace(name=name)


def test_values_are_normalised_so_equal_specs_have_equal_fingerprints():
    env = load_env("env1")
    same = env.replace(sigma_env=0.4, n_particles=np.int64(2000), x_range=[0, 60], q_prior=(0, 5000))
    assert same == env and same.fingerprint() == env.fingerprint()
    assert type(same.n_particles) is int and type(same.x_range[0]) is float and isinstance(same.x_range, tuple)
    moved = env.replace(start=[np.float32(1.0), 2])
    assert moved.start == (1.0, 2.0) and type(moved.start[1]) is float
    assert env.replace(sigma_env=1).sigma_env == 1.0 and type(env.replace(sigma_env=1).sigma_env) is float


def test_replace_of_an_unknown_field_is_a_value_error():
    with pytest.raises(ValueError, match="unknown env field"):
        load_env("env1").replace(n_particle=10)


def _preset_text(name="env1"):
    from importlib import resources

    return resources.files("ste_bench.envs").joinpath(f"{name}.toml").read_text()


@pytest.mark.parametrize(
    "old, new, needles",
    [
        ("max_steps = 300", "max_steps = 2.5", ["[episode] max_steps = 2.5", "must be an integer"]),
        ("n_particles = 2000", "n_particles = 2000.0", ["[filter] n_particles = 2000.0"]),
        ("\nsigma_env = 0.4", '\nsigma_env = "0.4"', ["[sensor] sigma_env = '0.4' (a string)"]),
        ("x = [0.0, 60.0]", "x = [0.0]", ["[area] x = [0.0]", "[low, high] pair"]),
        ("D = [1.0, 15.0]", "D = [nan, 5.0]", ["[ranges] D = [nan, 5.0]"]),
        ("convergence_threshold = 0.1", "convergence_threshold = inf", ["[filter] convergence_threshold = inf"]),
        ('name = "env1"', 'name = "../../escape"', ["env name '../../escape'", "not a safe name"]),
        ('name = "env1"', 'name = ""', ["env name ''", "not a safe name"]),
        ('name = "env1"', "name = 7", ["env name 7", "not a safe name"]),
        ("[start]", "[start]\nposition = [100.0, 0.0]", ["[start] position", "outside the area"]),
        ("[area]            # metres\nx = [0.0, 60.0]\ny = [0.0, 60.0]", "area = 5",
         ["`area` must be a table", "not 5"]),
        ("\nbeta = 0.25", "\nbeta = 0.25\nbeeta = 1", ["unknown key(s) 'beeta' in [sensor]"]),
        ('version = 1', 'version = 1\nextra = "x"', ["unknown key or table 'extra'"]),
        ("[sensor]", "[sensr]", ["missing key 'sensor'"]),
        ("\nsigma_env = 0.4", "\n", ["missing key 'sigma_env' ([sensor] sigma_env)"]),
        ("max_steps = 300", "max_steps = ", ["not valid TOML"]),
    ],
)
def test_bad_toml_files_name_the_file_and_the_key(tmp_path, old, new, needles):
    text = _preset_text()
    assert old in text
    path = tmp_path / "mine.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(ValueError, match=r"mine\.toml") as info:
        load_env(str(path))
    msg = str(info.value)
    assert str(path) in msg, msg
    for needle in needles:
        assert needle in msg, msg


def test_a_table_of_the_wrong_type_is_named(tmp_path):
    text = _preset_text()
    block = "[sensor]\nsigma_env = 0.4\nbeta = 0.25\n"
    assert block in text
    path = tmp_path / "mine.toml"
    path.write_text(text.replace(block, "").replace("version = 1", 'version = 1\nsensor = "loud"'))
    with pytest.raises(ValueError, match=r"mine.toml: `sensor` must be a table .*not 'loud' \(a string\)"):
        load_env(str(path))


def test_unreadable_toml_files_name_the_file(tmp_path):
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe")
    with pytest.raises(ValueError, match=r"binary.toml is not UTF-8 text"):
        load_env(str(binary))
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    with pytest.raises(ValueError, match=r"folder.toml is a directory"):
        load_env(str(folder))
    with pytest.raises(ValueError, match=r"folder.toml is a directory"):
        load_env(str(folder) + "/")
    with pytest.raises(ValueError, match=r"nope.toml does not exist"):
        load_env(str(tmp_path / "nope.toml"))


def test_every_preset_round_trips_through_a_toml_file(tmp_path):
    for name in PRESETS:
        path = tmp_path / f"{name}.toml"
        path.write_text(_preset_text(name))
        assert load_env(str(path)) == load_env(name)


@pytest.mark.parametrize(
    "item, frozen, line",
    [
        ("n_particles=abc", True, "--env-set n_particles=abc: must be an integer >= 2"),
        ("n_particles=2.5", True, "--env-set n_particles=2.5: must be an integer >= 2"),
        ('sigma_env="0.4"', True, "--env-set sigma_env=\"0.4\": must be a finite number > 0 (got a quoted"),
        ("sigma_env=true", True, "--env-set sigma_env=true: must be a finite number > 0"),
        ("x_range=[0.0]", False, "--env-set x_range=[0.0]: must be a [low, high] pair"),
        ("D_range=[nan,5]", False, "--env-set D_range=[nan,5]: must be a [low, high] pair of finite numbers"),
        ("convergence_threshold=inf", True, "--env-set convergence_threshold=inf: must be a finite number > 0"),
        ("convergence_metric=furlongs", True, "--env-set convergence_metric=furlongs: must be one of"),
        ("n_particles", True, "--env-set 'n_particles' must look like KEY=VALUE"),
        ("n_particles=[1,", True, "--env-set n_particles: value '[1,' does not parse"),
        ("name=x", True, "--env-set name: not an editable env field"),
        ("D_range=[1,2]", True, "--env-set D_range changes how scenarios are drawn"),
    ],
)
def test_env_set_errors_name_the_option_and_the_value(item, frozen, line):
    from ste_bench.envs.overrides import apply_env_overrides

    with pytest.raises(ValueError, match=f"^--env-set '?{item.partition('=')[0]}") as info:
        apply_env_overrides(load_env("env1"), [item], frozen=frozen)
    assert str(info.value).startswith(line), str(info.value)


def test_env_set_that_moves_a_fixed_source_outside_names_both():
    from ste_bench.envs.overrides import apply_env_overrides

    with pytest.raises(ValueError, match=r"--env-set x_range: env 'real_a': source = \(4.0, 8.0\) lies outside"):
        apply_env_overrides(load_env("real_a"), ["x_range=[0, 2]"], frozen=False)
    ok = apply_env_overrides(load_env("env1"), ["n_particles=500", "sigma_env=1"], frozen=True)
    assert (ok.n_particles, ok.sigma_env) == (500, 1.0)
