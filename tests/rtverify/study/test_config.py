"""Study configurations: shipped files load; bad files name file, key and expected type."""

import math
import textwrap

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

import pytest

from rtverify.study import CONFIG_DIR, ConfigError, load_config

GOOD = textwrap.dedent("""
    [simulation]
    t_end_s = 0.5
    t_metric_start_s = 0.25
    [controllers.pd]
    kind = "pd"
    delta_rad_s = 1e6
    [controllers.pd_ideal]
    kind = "pd"
    delta_rad_s = "inf"
    [[sweeps]]
    name = "a"
    controllers = ["pd", "pd_ideal"]
    omega0_rad_s = { start = 100.0, stop = 300.0, step = 100.0 }
    tau_m_s = { reciprocal = [800, 400] }
    """)


def write(tmp_path, text, name="cfg.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_shipped_configs_load():
    names = sorted(p.stem for p in CONFIG_DIR.glob("*.toml"))
    assert {"paper", "omega0_sweep", "tau_sweep"} <= set(names)
    from rtverify.refute import load_realistic_config
    from rtverify.refute._config import is_realistic_config

    for n in names:
        with open(CONFIG_DIR / f"{n}.toml", "rb") as fh:
            raw = tomllib.load(fh)
        if is_realistic_config(raw):            # a refutation scenario, not a study
            assert load_realistic_config(CONFIG_DIR / f"{n}.toml").candidates
            continue
        cfg = load_config(CONFIG_DIR / f"{n}.toml")
        assert cfg.all_specs()


def test_paper_contains_the_figure_sweeps():
    paper = load_config("paper")
    keys = {s.key() for s in paper.all_specs()}
    for n, sweep in (("omega0_sweep", "omega0"), ("tau_sweep", "tau")):
        sub = load_config(n)
        assert {s.key() for s in sub.specs(sweep)} <= keys
    om = paper.sweep("omega0").axis("omega0_rad_s")
    assert om[0] == 50.0 and om[-1] == 1000.0
    tau = paper.sweep("tau").axis("tau_m_s")
    assert math.isclose(min(tau), 1 / 800) and math.isclose(max(tau), 1 / 200)


def test_paper_study_stays_small_enough_for_the_time_budget():
    # reproduce must finish in < 3 min on 2 cores; the sweeps are ~ 0.1 s per scenario there
    paper = load_config("paper")
    assert len({s.key() for s in paper.all_specs()}) <= 400


def test_good_config_product(tmp_path):
    cfg = load_config(write(tmp_path, GOOD))
    specs = cfg.specs("a")
    assert len(specs) == 2 * 3 * 2
    assert specs[-1].options == (("delta_rad_s", math.inf),)
    assert {s.tau_m_s for s in specs} == {1 / 800, 1 / 400}
    assert all(s.t_end_s == 0.5 for s in specs)


@pytest.mark.parametrize("edit, key, expected", [
    (('omega0_rad_s = { start = 100.0, stop = 300.0, step = 100.0 }', 'omega0_rad_s = "fast"'),
     "sweeps[0].omega0_rad_s", "a positive number"),
    (('omega0_rad_s = { start = 100.0, stop = 300.0, step = 100.0 }', 'omega0_rad_s = [100.0, -1]'),
     "sweeps[0].omega0_rad_s[1]", "a positive number"),
    (('t_end_s = 0.5', 't_end_s = "long"'), "simulation.t_end_s", "a positive number"),
    (('kind = "pd"\ndelta_rad_s = 1e6', 'kind = "lqg"'), "controllers.pd.kind", "one of"),
    (('controllers = ["pd", "pd_ideal"]', 'controllers = ["pd", "nope"]'),
     "sweeps[0].controllers[1]", "a controller name"),
    (('controllers = ["pd", "pd_ideal"]', 'controllers = "pd"'),
     "sweeps[0].controllers", "a non-empty list of strings"),
    (('tau_m_s = { reciprocal = [800, 400] }', 'tau_m_s = { reciprocal = 400 }'),
     "sweeps[0].tau_m_s.reciprocal", "a non-empty list"),
    (('tau_m_s = { reciprocal = [800, 400] }', 'tau_m_s = { start = 1.0 }'),
     "sweeps[0].tau_m_s", "a positive number, a non-empty list of positive numbers, or a table {start, stop, step}"),
    (('[simulation]', '[simulaton]'), "simulaton", "one of the known keys"),
    (('name = "a"', 'name = 3'), "sweeps[0].name", "a non-empty string"),
    (('delta_rad_s = 1e6', 'delta_rad_s = -5.0'), "controllers.pd.delta_rad_s",
     "a positive number"),
])
def test_bad_config_names_file_key_and_type(tmp_path, edit, key, expected):
    old, new = edit
    assert old in GOOD
    p = write(tmp_path, GOOD.replace(old, new, 1), name="broken_study.toml")
    with pytest.raises(ConfigError) as exc:
        load_config(p)
    msg = str(exc.value)
    assert msg.startswith("broken_study.toml: ")
    assert f"key `{key}`" in msg
    assert f"expected {expected}" in msg
    assert exc.value.key == key


def test_invalid_toml_names_file(tmp_path):
    p = write(tmp_path, "[simulation\nx=1", name="garbage.toml")
    with pytest.raises(ConfigError, match=r"^garbage\.toml: key `<document>`: expected valid TOML"):
        load_config(p)


def test_missing_required_key(tmp_path):
    p = write(tmp_path, GOOD.replace('omega0_rad_s = { start = 100.0, stop = 300.0, '
                                     'step = 100.0 }\n', ''), name="m.toml")
    with pytest.raises(ConfigError, match=r"m\.toml: key `sweeps\[0\]\.omega0_rad_s`: "
                                          r"expected a positive number.*missing"):
        load_config(p)


def test_certify_limit_routes(tmp_path):
    base = GOOD + '[certify]\ncontrollers = ["pd"]\nomega0_rad_s = [400.0]\n'
    assert load_config(write(tmp_path, base)).certify["limit_routes"] == ("analytic",)
    cfg = load_config(write(tmp_path, base + 'limit_routes = ["floquet", "analytic"]\n'))
    assert cfg.certify["limit_routes"] == ("analytic", "floquet")
    for bad in ('["lmi"]', '["analytic", "exact"]', '"lmi"'):
        p = write(tmp_path, base + f"limit_routes = {bad}\n", name="broken_study.toml")
        with pytest.raises(ConfigError) as exc:
            load_config(p)
        assert exc.value.key == "certify.limit_routes"
