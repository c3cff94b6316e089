"""Bad configs: a one-line InputError naming the file, the key and the allowed values."""
import copy

import pytest
import yaml

from imm_ns.errors import InputError
from imm_ns.figures.kinds import find_config, load_scene
from imm_ns.figures.kinds import parse_config

BASE = yaml.safe_load(find_config("fig3").read_text())


def _with(path, value):
    data = copy.deepcopy(BASE)
    node = data
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


CASES = [
    (("colour",), 1, "unknown key 'colour'"),
    (("params", "xii"), 1, "params: unknown key 'xii'"),
    (("params", "q"), -0.5, "q: expected a number >= 0"),
    (("params", "beta"), -1, "beta: expected a number >= 0"),
    (("params", "xi"), "lots", "xi: expected a number"),
    (("params", "xi"), 0.01, None),        # below threshold: detected when evaluated
    (("params", "beta"), 0.0, "beta = 0 (the stochastic thermostat, no drag) fixes xi"),
    (("alpha", "start"), -0.1, "alpha must lie in [0, 1]"),
    (("alpha", "stop"), 1.5, "alpha must lie in [0, 1]"),
    (("alpha", "num"), 0, "empty alpha grid"),
    (("alpha", "num"), 2.5, "expected an integer >= 1"),
    (("panels", 0, "d"), 1, "d: expected an integer >= 2"),
    (("panels", 0, "d"), 2.5, "d: expected an integer >= 2"),
    (("panels",), [], "panels: expected a non-empty list"),
    (("series", 0, "model"), "hard-spheres", "unknown model 'hard-spheres'; allowed: imm, ihs"),
    (("series", 0, "quantity"), "viscosity", "unknown quantity 'viscosity'; allowed: xi, zeta"),
    (("series", 0, "quantity"), "Delta_quadratic", "exists for model ihs only"),
    (("series", 0, "variant"), "E9", "unknown variant 'E9'"),
    (("series", 0, "style"), {"colour": "k"}, "style: unknown key 'colour'"),
    (("series", 1, "column"), "eta_ratio_imm", "repeats series[0]"),
    (("figure",), KeyError, "missing key 'figure'"),
    (("series", 0, "quantity"), KeyError, "missing key 'quantity'"),
    (("simulated",), [{"model": "imm", "alpha": [1.2]}], "simulated[0].alpha: alpha must lie in [0, 1]"),
    (("simulated",), [{"model": "imm", "alpha": [0.5], "particles": 1}], "particles: expected an integer in [1000, 10000000]"),
    (("simulated",), [{"model": "imm", "alpha": [0.5], "particles": 500}], "particles: expected an integer in [1000"),
    (("output",), "../x", "output: expected a file stem"),
]


@pytest.mark.parametrize("path,value,message", CASES)
def test_bad_config_is_one_line_error(path, value, message):
    data = _with(path, value)
    if message is None:
        from imm_ns.figures.kinds import evaluate
        with pytest.raises(InputError, match="no steady state") as exc:
            evaluate(parse_config(data, "fig3.yaml"))
    else:
        with pytest.raises(InputError) as exc:
            parse_config(data, "fig3.yaml")
        assert message in str(exc.value)
    assert str(exc.value).startswith("fig3.yaml") or "no steady state" in str(exc.value)
    assert "\n" not in str(exc.value)


def test_yaml_1e_minus_3_is_a_number():
    """PyYAML reads 1e-3 as a string (YAML 1.1); it is accepted as the number meant."""
    data = yaml.safe_load("x: 1e-3")
    assert data["x"] == "1e-3"
    scene = parse_config(_with(("params", "xi"), "2e0"), "f.yaml")
    assert scene.series_params(scene.series[0], 2).xi == 2.0
    scene = parse_config(_with(("alpha", "stop"), "1e-0"), "f.yaml")
    assert scene.alpha[-1] == 1.0


def test_not_yaml_and_missing_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("figure: [unclosed\n")
    with pytest.raises(InputError, match="bad.yaml: not valid YAML at line"):
        load_scene(bad)
    with pytest.raises(InputError, match="cannot read config"):
        load_scene(tmp_path / "missing.yaml")
    top = tmp_path / "list.yaml"
    top.write_text("- 1\n- 2\n")
    with pytest.raises(InputError, match="expected a YAML mapping of keys .*, got a list"):
        load_scene(top)
    empty = tmp_path / "empty.yaml"              # issue 9: was "got NoneType"
    empty.write_text("# nothing\n")
    with pytest.raises(InputError, match="the config is empty; expected a YAML mapping"):
        load_scene(empty)


def test_bad_mathtext_names_the_label(tmp_path):
    """Issue 9: a label mathtext cannot parse is named (where and text), in one line."""
    from click.testing import CliRunner

    from imm_ns.cli import main
    from imm_ns.figures.kinds import find_config
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(find_config("fig3").read_text().replace('label: "(a) $d=2$"', 'label: "(a) $d=\\\\frac{2$"'))
    assert "frac" in cfg.read_text()
    r = CliRunner().invoke(main, ["plot", "--config", str(cfg), "--out", str(tmp_path / "o")])
    err = r.stderr.strip()
    assert r.exit_code == 2 and "\n" not in err and "panels[0].label" in err and "is not valid mathtext" in err, err


def test_unsafe_yaml_tag_is_refused(tmp_path):
    evil = tmp_path / "evil.yaml"
    evil.write_text("figure: !!python/object/apply:os.system ['true']\n")
    with pytest.raises(InputError, match="not valid YAML"):
        load_scene(evil)


def test_every_shipped_config_parses():
    from imm_ns.figures.kinds import builtin_names
    for name in builtin_names():
        scene = load_scene(find_config(name))
        assert scene.name == name == scene.output


def test_fig2_has_difference_insets_and_bad_insets_are_one_line_errors():
    """Issue 9: Fig. 2's two IHS lines differ by < 0.013: each panel carries an inset of their difference."""
    import copy

    import yaml

    from imm_ns.figures.kinds import find_config, load_builtin

    from imm_ns.figures.kinds import parse_config
    scene = load_builtin("fig2")
    assert all(p.inset is not None and (p.inset.a, p.inset.b) == (2, 1) for p in scene.panels)
    assert scene.series[2].quantity == "Delta_quadratic" and scene.series[1].quantity == "Delta"
    raw = yaml.safe_load(find_config("fig2").read_text())
    for inset, needle in (({"difference": [1, 1]}, "two different series indices"),
                          ({"difference": [0, 7]}, "two different series indices"),
                          ({"difference": [2, 1], "bounds": [0.9, 0.1, 0.5, 0.3]}, "inside the panel"),
                          ({"difference": [2, 1], "where": 1}, "unknown key 'where'")):
        bad = copy.deepcopy(raw)
        bad["panels"][0]["inset"] = inset
        with pytest.raises(InputError) as exc:
            parse_config(bad, "fig2.yaml")
        assert needle in str(exc.value) and "panels[0].inset" in str(exc.value)
    bad = copy.deepcopy(raw)
    bad["axes"]["legend"] = "somewhere"
    with pytest.raises(InputError, match="axes.legend: unknown location"):
        parse_config(bad, "fig2.yaml")


def _fig3(**changes):
    data = yaml.safe_load(find_config("fig3").read_text())
    for key, value in changes.items():
        if key == "xi":
            data["params"]["xi"] = value
        else:
            data[key] = value
    return data


def test_labels_follow_xi_and_a_contradicting_literal_is_warned_once():
    """A description with <xi> shows the config's xi*_s (any number of digits, no warning: the filled value is
    shown to 6 digits, and was once re-read and warned about, found by the fuzzed configs); a literal
    "xi*_s = 0.62" with another xi is warned about, naming where."""
    import warnings
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        scene = parse_config(_fig3(xi=1.2345678, description="eta vs alpha, xi*_s = <xi>"), "c.yaml")
    assert not w and "xi*_s = 1.23457" in scene.description
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        parse_config(_fig3(xi=1.0, description="eta vs alpha, xi*_s = 0.62"), "c.yaml")
    assert len(w) == 1 and "c.yaml" in str(w[0].message) and "says xi*_s = 0.62" in str(w[0].message)


def test_a_bad_config_gets_its_error_alone():
    """Warnings raised while parsing a config that then fails are not shown: the error is the one line."""
    import subprocess
    import sys
    import tempfile
    from pathlib import Path
    data = _fig3(xi=1.0, description="eta vs alpha, xi*_s = 0.62")
    data["alpha"]["num"] = 5                                  # the DSMC alpha 0.2 is then off the grid
    with tempfile.TemporaryDirectory() as tmp:
        cfg = Path(tmp) / "c.yaml"
        cfg.write_text(yaml.safe_dump(data))
        r = subprocess.run([sys.executable, "-m", "imm_ns.cli", "plot", "--config", str(cfg), "--out",
                            str(Path(tmp) / "out"), "--no-sim"], capture_output=True, text=True)
    err = r.stderr.splitlines()
    assert r.returncode == 2 and len(err) == 1 and err[0].startswith("imm-ns: error: ") and "alpha grid" in err[0], r.stderr


def test_fast_yaml_loader_reads_what_safe_load_reads():
    """read_config parses with libyaml's CSafeLoader where PyYAML has it: every shipped config gives the
    document yaml.safe_load gives, and a text libyaml refuses gets the pure-Python parser's message."""
    from imm_ns.figures.config import FAST_LOADER, builtin_names, read_config
    if yaml.__with_libyaml__:
        assert FAST_LOADER is yaml.CSafeLoader
    for name in builtin_names():
        path = find_config(name)
        assert read_config(path) == yaml.safe_load(path.read_text(encoding="utf-8")), name


def test_yaml_error_words_are_the_pure_python_parsers(tmp_path):
    from imm_ns.figures.config import read_config
    bad = tmp_path / "bad.yaml"
    bad.write_text("figure: fig3\nparams: {q: 1\n", encoding="utf-8")
    try:
        yaml.safe_load(bad.read_text())
    except yaml.YAMLError as exc:
        expected = " ".join(str(exc.problem).split())
    with pytest.raises(InputError) as err:
        read_config(bad)
    assert expected in str(err.value)


def test_a_tab_is_refused_as_safe_load_refuses_it(tmp_path):
    """libyaml would take the tab after a value for whitespace; yaml.safe_load refuses it, and so does
    read_config (found by review: the C loader had widened what configs are accepted)."""
    from imm_ns.figures.config import read_config
    text = find_config("fig3").read_text(encoding="utf-8").replace("figure: fig3", "figure: fig3\t", 1)
    assert "fig3\t" in text
    with pytest.raises(yaml.YAMLError):
        yaml.safe_load(text)
    bad = tmp_path / "tab.yaml"
    bad.write_text(text, encoding="utf-8")
    with pytest.raises(InputError, match="not valid YAML"):
        read_config(bad)
