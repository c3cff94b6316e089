"""The command line: plot, table, check; exit status 2 and nothing written on bad input."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from imm_ns.figures import records
from imm_ns.cli import main
from imm_ns.figures.kinds import evaluate
from imm_ns.figures.records import read_csv
from imm_ns.figures.kinds import builtin_names, find_config, load_scene

from imm_ns.studies.golden import SHIPPED_GOLDEN as GOLDEN


def run(*args):
    return CliRunner().invoke(main, list(args))


def assert_usage_error(result, *needles):
    assert result.exit_code == 2, result.output
    err = result.stderr.strip()
    assert err.startswith("imm-ns: error: ") and "\n" not in err, err
    for n in needles:
        assert n in err, err
    assert "Traceback" not in result.output


def test_plot_one_figure(tmp_path):
    r = run("plot", "fig3", "--out", str(tmp_path))
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig3.csv", "fig3.png"]
    assert (tmp_path / "fig3.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    cols, meta = read_csv(tmp_path / "fig3.csv")
    want, _ = evaluate(load_scene(find_config("fig3")))
    for k in want:
        np.testing.assert_array_equal(cols[k], want[k])        # %.17g round-trips exactly
    assert meta["figure"] == "fig3"


def test_plot_all(tmp_path):
    r = run("plot", "all", "--out", str(tmp_path / "new"))
    assert r.exit_code == 0, r.output
    names = sorted(p.name for p in (tmp_path / "new").iterdir())
    assert names == sorted([f"{n}.csv" for n in builtin_names()] + [f"{n}.png" for n in builtin_names()])
    assert builtin_names() == [f"fig{k}" for k in range(1, 10)]


def test_plot_custom_config(tmp_path):
    cfg = tmp_path / "mine.yaml"
    cfg.write_text(find_config("fig3").read_text().replace("figure: fig3", "figure: mine").replace("xi: 1.0", "xi: 2.5"))
    r = run("plot", "--config", str(cfg), "--out", str(tmp_path / "o"), "--no-png", "--no-sim")
    assert r.exit_code == 0, r.output
    cols, meta = read_csv(tmp_path / "o" / "mine.csv")
    assert meta["columns"]["eta_ratio_imm_d2"]["xi"] == 2.5
    assert cols["eta_ratio_imm_d2"][-1] == pytest.approx(1.0)


@pytest.mark.parametrize("args,needles", [
    (["plot", "fig99"], ["unknown figure 'fig99'", "fig1"]),
    (["plot"], ["name a figure"]),
    (["plot", "--config", "nope.yaml"], ["--config: no such file: nope.yaml", "imm-ns config NAME"]),
])
def test_plot_bad_input_writes_nothing(tmp_path, args, needles):
    out = tmp_path / "out"
    r = run(*args, "--out", str(out))
    assert_usage_error(r, *needles)
    assert not out.exists()


def test_plot_below_threshold_writes_nothing_even_beside_good_figures(tmp_path):
    cfg = tmp_path / "low.yaml"
    cfg.write_text(find_config("fig4").read_text().replace("figure: fig4", "figure: low").replace("xi: 1.0", "xi: 1e-3"))
    out = tmp_path / "out"
    r = run("plot", "fig3", "--config", str(cfg), "--out", str(out))
    assert_usage_error(r, "no steady state", "threshold")
    assert not out.exists()


def test_interrupted_write_leaves_nothing(tmp_path, monkeypatch):
    def boom(src, dst):
        raise KeyboardInterrupt
    from imm_ns import files
    monkeypatch.setattr(files.os, "replace", boom)
    with pytest.raises(KeyboardInterrupt):
        records.write_csv(tmp_path / "x.csv", {"alpha": np.array([0.5])}, {"figure": "x"})
    assert list(tmp_path.iterdir()) == []


def test_table_text():
    r = run("table", "--d", "2")
    assert r.exit_code == 0, r.output
    lines = r.output.strip().splitlines()
    assert lines[0].startswith("# imm-ns") and "beta = 0.5" in lines[0] and "xi*_s = 1" in lines[0]
    assert lines[1].split()[:3] == ["model", "alpha", "xi"]
    assert len(lines) == 2 + 22
    assert lines[-1].split()[:2] == ["ihs", "1"]


def test_table_csv_columns_and_values():
    r = run("table", "--d", "3", "--format", "csv", "--alpha", "0.3,0.5", "--model", "imm")
    assert r.exit_code == 0, r.output
    header, *rows = r.output.strip().splitlines()
    assert header.startswith("model,d,q,beta,xi,alpha,a2,Delta,eta,eta_ratio,kappa,kappa_ratio,mu,eD")
    assert len(rows) == 2
    row = dict(zip(header.split(","), rows[1].split(",")))
    assert row["model"] == "imm" and float(row["alpha"]) == 0.5 and float(row["xi"]) == 1.0
    from imm_ns.models.imm import kurtosis_steady
    assert float(row["a2"]) == kurtosis_steady(0.5, 3, 1.0)


def test_table_threshold_reports_xi_used_and_json():
    r = run("table", "--d", "2", "--xi", "threshold", "--beta", "0", "--format", "json", "--alpha", "0:1:5")
    assert r.exit_code == 0, r.output
    rows = json.loads(r.output)["rows"]
    assert len(rows) == 10
    imm_rows = [x for x in rows if x["model"] == "imm"]
    for x in imm_rows:
        assert x["xi"] == pytest.approx((1 - x["alpha"] ** 2) / 4, rel=1e-15, abs=1e-300)
        assert x["gamma"] == 0.0


def test_table_variant_switch():
    a = run("table", "--format", "csv", "--alpha", "0.5", "--model", "ihs").output.splitlines()[1].split(",")
    b = run("table", "--format", "csv", "--alpha", "0.5", "--model", "ihs", "--variant", "printed").output.splitlines()[1].split(",")
    assert b[-1] == "printed" and a[-1] == "derived"
    assert float(a[13]) != float(b[13])      # eD changes with E3/E4


@pytest.mark.parametrize("args,needles", [
    (["--d", "1"], ["d: expected an integer >= 2"]),
    (["--d", "2.5"], ["d: expected an integer >= 2"]),
    (["--q", "-1"], ["q: expected a number >= 0"]),
    (["--beta", "-1"], ["beta: expected a number >= 0"]),
    (["--xi", "0.01"], ["no steady state", "threshold"]),
    (["--xi", "0.5", "--beta", "0"], ["beta = 0"]),
    (["--alpha", "0.5,1.5"], ["alpha must lie in [0, 1]"]),
    (["--alpha", "0:1:0"], ["empty alpha grid"]),
    (["--alpha", ","], ["empty alpha list"]),
    (["--model", "hs"], ["--model", "imm, ihs, both"]),
    (["--variant", "E7"], ["unknown variant"]),
    (["--format", "xml"], ["text, csv, json"]),
    (["--bogus"], ["No such option"]),
])
def test_table_bad_input(args, needles):
    assert_usage_error(run("table", *args), *needles)


def test_table_does_not_import_matplotlib():
    code = ("import sys\nfrom imm_ns.cli import main\n"
            "try:\n    main(['table', '--d', '2'])\nexcept SystemExit as e:\n    assert e.code == 0, e.code\n"
            "assert 'matplotlib' not in sys.modules, 'matplotlib imported'\n"
            "assert 'yaml' not in sys.modules, 'yaml imported'\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


def test_check_command(tmp_path, monkeypatch):
    r = run("check", "--golden", str(GOLDEN))
    assert r.exit_code == 0, r.output
    assert "9 of 9 figures match" in r.output
    for name in builtin_names():
        (tmp_path / f"{name}.csv").write_text((GOLDEN / f"{name}.csv").read_text())
    text = (tmp_path / "fig5.csv").read_text().splitlines()
    text[-3] = text[-3].replace(",", ",9", 1)       # corrupt one value of the last rows
    (tmp_path / "fig5.csv").write_text("\n".join(text) + "\n")
    r = run("check", "--golden", str(tmp_path))
    assert r.exit_code == 1
    assert "FAIL  fig5" in r.output and "expected" in r.output and "relative error" in r.output


@pytest.mark.parametrize("old,new,needle", [
    (r'ylabel: "[^"]*"', 'ylabel: "$\\\\frac{$"', "axes.ylabel"),
    ("color: k, linestyle: \"-\"", "color: notacolour, linestyle: \"-\"", "not a matplotlib color"),
    ("num: 201", "num: 1e9", "at most 100000 points"),
])
def test_plot_bad_style_writes_nothing(tmp_path, old, new, needle):
    import re
    text = find_config("fig3").read_text()
    bad = re.sub(old, lambda m: new, text, count=1) if old.startswith("ylabel") and "[" in old else text.replace(old, new, 1)
    assert bad != text, old
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(bad)
    out = tmp_path / "out"
    assert_usage_error(run("plot", "fig1", "--config", str(cfg), "--out", str(out)), needle)
    assert not out.exists()


def test_review_fixes(tmp_path):
    # repeated YAML key
    cfg = tmp_path / "dup.yaml"
    cfg.write_text(find_config("fig3").read_text() + "figure: again\n")
    assert_usage_error(run("plot", "--config", str(cfg), "--out", str(tmp_path / "o")), "appears twice")
    # an IMM erratum on an IHS series
    cfg.write_text(find_config("fig3").read_text().replace('quantity: eta_ratio, label: "IHS',
                                                           'quantity: eta_ratio, variant: E1, label: "IHS'))
    assert_usage_error(run("plot", "--config", str(cfg), "--out", str(tmp_path / "o")), "E1 concerns model imm")
    assert not (tmp_path / "o").exists()
    # empty list item, repeated errata id
    assert_usage_error(run("table", "--alpha", "0.3,,0.5"), "empty item")
    assert_usage_error(run("table", "--variant", "E1,E1"), "unknown variant")
    # unwritable output folder
    assert_usage_error(run("plot", "fig3", "--out", "/proc/imm-ns-test"), "cannot write")
    # check needs an existing golden folder
    assert_usage_error(run("check", "--golden", str(tmp_path / "none")), "not found")
    # written files are readable by others (not mkstemp's 0600)
    r = run("plot", "fig3", "--out", str(tmp_path / "p"), "--no-png")
    assert r.exit_code == 0
    assert (tmp_path / "p" / "fig3.csv").stat().st_mode & 0o044 == 0o044


def test_table_json_is_valid_at_a_pole():
    r = run("table", "--d", "2", "--xi", "threshold", "--beta", "0", "--q", "1.0625", "--model", "imm",
            "--format", "json", "--alpha", "0")
    assert r.exit_code == 0, r.output
    row = json.loads(r.stdout)["rows"][0]                   # strict JSON: no NaN/Infinity tokens
    assert row["Delta"] is None
    assert "Infinity" not in r.stdout and "NaN" not in r.stdout
    assert "imm-ns: warning:" in r.stderr


def test_past_a_pole_warns():
    import warnings
    import imm_ns.models.numerics as nm
    from imm_ns.models.transport import coefficients
    nm._warned.discard("beyond-pole")
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        c = coefficients("imm", [0.0, 0.3], d=2, q=2.0, beta=0.0, xi="threshold")
    assert np.all(c["kappa"] < 0)                       # the formula's value, flagged
    assert any("past a pole" in str(x.message) for x in w)


def test_errata_command_lists_the_errata_and_their_impact():
    """`imm-ns errata` crashed on the unsteady figures (USeries has no model; issue 17 item 1): it lists the
    four errata and their impact on Figs. 1-6 and says why Figs. 7-8 have none."""
    r = run("errata")
    assert r.exit_code == 0, r.output
    assert all(f"E{k} (" in r.output for k in range(1, 5)) and "| fig2 | E1 |" in r.output
    assert "Figs. 7-8 (unsteady states) solve the derived equations only" in r.output


def test_table_writes_alpha_as_given_and_no_negative_zero():
    """Issue 17 item 8: the alpha grid 0:1:11 is 0, 0.1, ..., 1 exactly as decimals (linspace gave
    0.30000000000000004), and an unsteady row at alpha = 1 prints no -0."""
    import csv
    import io
    rows = list(csv.DictReader(io.StringIO(run("table", "--d", "2", "--format", "csv").output)))
    assert [r["alpha"] for r in rows if r["model"] == "imm"] == ["0.0", "0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7",
                                                                  "0.8", "0.9", "1.0"]
    out = run("table", "--model", "imm", "--d", "3", "--alpha", "1", "--theta", "0.5", "--xi", "0.5,2", "--format",
              "csv").output
    fields = [f for line in out.splitlines() if not line.startswith("#") for f in line.split(",")]
    assert fields and "-0" not in fields and "-0.0" not in fields, out


def test_plot_help_and_readme_count_the_shipped_figures():
    """plot --help names no figure that is not shipped, and the README's 'all N figures' is the shipped count
    (both said fig1 ... fig8 / eight after fig9 was added)."""
    import re
    text = CliRunner().invoke(main, ["plot", "--help"]).output
    assert set(re.findall(r"fig\d+", text)) <= set(builtin_names())
    readme = (Path(__file__).parent.parent / "README.md").read_text()
    words = {"six": 6, "seven": 7, "eight": 8, "nine": 9, "ten": 10, "eleven": 11, "twelve": 12}
    counts = re.findall(r"all (\w+) figures", readme)
    assert counts and all(words.get(c, c) == len(builtin_names()) for c in counts), counts
