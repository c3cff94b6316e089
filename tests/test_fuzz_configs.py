"""Fuzzed configs (hypothesis generating YAML): exit 0 with files, or exit 2 with one line and no file."""
import copy

import yaml
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imm_ns.cli import main
from imm_ns.figures.kinds import find_config

BASE = yaml.safe_load(find_config("fig3").read_text())
BASE["alpha"]["num"] = 5

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10, 10**12), st.floats(allow_nan=True, allow_infinity=True),
                    st.text(max_size=12), st.sampled_from(["threshold", "1e-3", "imm", "ihs", "a2", "$\\alpha", "$x^$",
                                                           "nan", "inf", "-1", "derived", "printed", "E1"]))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                      st.dictionaries(st.text(max_size=6), inner, max_size=3)),
                      max_leaves=6)
KEYS = ["figure", "params", "alpha", "panels", "series", "simulated", "axes", "output", "figsize", "description",
        "q", "beta", "xi", "start", "stop", "num", "d", "label", "ylim", "model", "quantity", "variant", "style",
        "color", "linestyle", "linewidth", "column", "xlabel", "ylabel", "xlim", "label_at", "bogus"]


@st.composite
def mutated_from(draw, base, keys, values):
    """``base`` with one to three random edits: a key (of ``keys``, or a list index) deleted or set to a
    value drawn from ``values``, at a random path into the nesting."""
    data = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        node = data
        path = draw(st.lists(st.sampled_from(keys + [0, 1]), min_size=1, max_size=3))
        for key in path[:-1]:
            if isinstance(node, dict) and key in node and isinstance(node[key], (dict, list)):
                node = node[key]
            elif isinstance(node, list) and isinstance(key, int) and key < len(node) and isinstance(node[key], (dict, list)):
                node = node[key]
        last = path[-1]
        if isinstance(node, dict):
            if draw(st.booleans()) and last in node:
                del node[last]
            elif not isinstance(last, int):
                node[last] = draw(values)
        elif isinstance(node, list) and isinstance(last, int) and last < len(node):
            node[last] = draw(values)
    return data


def mutated():
    return mutated_from(BASE, KEYS, values)


def _check(result, out):
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    assert "Traceback" not in result.output
    if result.exit_code == 0:
        assert out.is_dir() and any(out.iterdir())
    else:
        assert result.exit_code == 2, (result.exit_code, result.output)
        err = result.stderr.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("imm-ns: error: "), result.stderr
        assert not out.exists()


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=mutated())
def test_fuzzed_config(tmp_path_factory, data):
    tmp = tmp_path_factory.mktemp("fuzz")
    cfg = tmp / "c.yaml"
    cfg.write_text(yaml.safe_dump(data, allow_unicode=True))
    out = tmp / "out"
    _check(CliRunner().invoke(main, ["plot", "--config", str(cfg), "--out", str(out)]), out)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.text(max_size=80))
def test_fuzzed_yaml_text(tmp_path_factory, text):
    tmp = tmp_path_factory.mktemp("fuzzt")
    cfg = tmp / "c.yaml"
    cfg.write_text(text)
    out = tmp / "out"
    _check(CliRunner().invoke(main, ["plot", "--config", str(cfg), "--out", str(out)]), out)


# -- hostile configs (issue 10): encodings, nesting, huge integers, aliases, sizes, figure ranges, labels --
# Each case runs ``imm-ns plot`` in a forked child limited to 1 GiB more address space and 20 s
# (tests/isolate.py): it must end with exit 0 and its files, or exit 2 with exactly one stderr line
# ``imm-ns: error: ...`` and no output folder; never a traceback, a hang or an out-of-memory.

import isolate  # noqa: E402

TEXT = find_config("fig3").read_text().replace("num: 201", "num: 5")
NUMBERS = ["q: 0.5", "beta: 0.5", "xi: 1.0", "start: 0.0", "stop: 1.0", "num: 5", "d: 2", "d: 3"]
LIMIT = 256 * 1024                 # the config size limit (scene.MAX_CONFIG_BYTES)


def _laughs(fanout, levels):
    lines = ["lol0: &lol0 [ha]"]
    lines += [f"lol{i}: &lol{i} [" + ", ".join([f"*lol{i - 1}"] * fanout) + "]" for i in range(1, levels + 1)]
    return "\n".join(lines) + "\n"


@st.composite
def hostile_change(draw, text):
    kind = draw(st.sampled_from(["nesting", "integer", "aliases", "size", "count", "figure", "label", "unicode"]))
    if kind == "nesting":
        n = draw(st.one_of(st.integers(1, 40), st.integers(1, 3000)))
        opener = draw(st.sampled_from(["[", "{a: ", "- "]))
        closed = draw(st.booleans())
        if opener == "- ":                            # block sequences, one per indentation level
            value = "\n" + "".join(" " * (2 * i) + "- \n" for i in range(min(n, 400)))
        else:
            value = opener * n + (("]" if opener == "[" else "}") * n if closed else "")
        target = draw(st.sampled_from(["extra: ", "figure: fig3", "description: "]))
        return text + f"extra: {value}\n" if target == "extra: " else text.replace(target, target.split(":")[0] + ": " + value, 1)
    if kind == "integer":
        key = draw(st.sampled_from(NUMBERS))
        digits = draw(st.sampled_from([17, 308, 309, 310, 400, 4300, 4301, 6000]))
        sign = draw(st.sampled_from(["", "-", "+"]))
        number = draw(st.sampled_from([f"{sign}1{'0' * digits}", f"{sign}9.9e{digits}", f"{sign}0x{'f' * (digits // 4)}"]))
        return text.replace(key, f"{key.split(':')[0]}: {number}", 1)
    if kind == "aliases":
        fanout, levels = draw(st.integers(1, 10)), draw(st.integers(1, 12))
        use = draw(st.sampled_from(["", "description", "figure", "label"]))
        text = text.replace("figure: fig3", _laughs(fanout, levels) + "figure: fig3")
        if use == "description":
            text = text.replace('description: "', f'description: *lol{levels} #"', 1)
        elif use == "figure":
            text = text.replace("figure: fig3", f"figure: *lol{levels}", 1)
        elif use == "label":
            text = text.replace('label: "(a) $d=2$"', f"label: *lol{levels}", 1)
        return text
    if kind == "size":
        what = draw(st.sampled_from(["pad", "num"]))
        if what == "num":
            num = draw(st.sampled_from([1, 2, 99_999, 100_000, 100_001, 10**7, 10**9, 10**18, "1e9", "1.0e+300"]))
            return text.replace("num: 5", f"num: {num}", 1)
        size = draw(st.sampled_from([LIMIT - 200, LIMIT, LIMIT + 1, 4 * LIMIT]))
        line = "#" + "x" * 98 + "\n"
        return text + line * max(0, (size - len(text.encode())) // len(line))
    if kind == "count":
        panels, series = draw(st.sampled_from([1, 8, 9, 50])), draw(st.sampled_from([1, 32, 33, 200]))
        body = "panels:\n" + "".join(f"  - {{d: {2 + i % 5}}}\n" for i in range(panels))
        body += "series:\n" + "".join(f"  - {{model: imm, quantity: eta_ratio, column: c{j}}}\n" for j in range(series))
        body += "figsize: [30, 30]\n"
        start, end = text.index("panels:"), text.index("axes:")
        return text[:start] + body + text[end:]
    if kind == "figure":
        extreme = st.one_of(st.sampled_from([0, -0.0, 1e-300, 1e-100, 1e-9, 0.5, 1, 1.5, 2, 4, 30, 31, 1e100, 1e300,
                                             -1e300, "1e308", "-1e308", "nan", "inf"]),
                            st.floats(allow_nan=False, width=32))
        lo, hi = draw(extreme), draw(extreme)
        where = draw(st.sampled_from(["figsize", "ylim", "xlim"]))
        pair = f"[{lo}, {hi}]"
        if where == "figsize":
            return text + f"figsize: {pair}\n"
        if where == "ylim":
            return text.replace("{d: 2,", f"{{d: 2, ylim: {pair},", 1)
        return text.replace("axes: {", f"axes: {{xlim: {pair}, ", 1)
    if kind == "label":
        n = draw(st.integers(0, 60))
        inner = draw(st.sampled_from(["{", "\\left(", "\\sqrt{", "x^{", "\\frac{1}{"]))
        close = "\\right)" if inner == "\\left(" else "}"
        label = "$" + inner * n + "x" + close * n + "$"
        key = draw(st.sampled_from(['label: "(a) $d=2$"', 'label: "IMM, Eq. (5.14)"']))
        return text.replace(key, "label: " + yaml.safe_dump(label, width=10**6).strip().removesuffix("...").strip(), 1)
    chars = draw(st.text(st.characters(min_codepoint=0x80, max_codepoint=0x10FFFF, blacklist_categories=["Cs"]),
                         min_size=1, max_size=8))
    return text.replace('description: "', 'description: "' + chars.replace("\\", "").replace('"', ""), 1)


@st.composite
def hostile_config(draw):
    text = TEXT
    for _ in range(draw(st.integers(1, 2))):
        text = draw(hostile_change(text))
    codec = draw(st.sampled_from(["utf-8"] * 6 + ["utf-8-sig", "latin-1", "cp1252", "utf-16", "utf-16-le",
                                                  "utf-16-be", "utf-32", "shift_jis", "bytes"]))
    if codec == "bytes":
        raw = text.encode()
        at = draw(st.integers(0, len(raw)))
        return raw[:at] + draw(st.binary(min_size=1, max_size=64)) + raw[at:]
    return text.encode(codec, errors="replace")


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                  HealthCheck.too_slow, HealthCheck.data_too_large])
@given(raw=hostile_config())
def test_hostile_config(tmp_path_factory, raw):
    tmp = tmp_path_factory.mktemp("hostile")
    cfg = tmp / "c.yaml"
    cfg.write_bytes(raw)
    out = tmp / "out"
    r = isolate.run_cli(["plot", "--config", str(cfg), "--out", str(out), "--no-sim"])
    assert not r.timed_out, r
    assert r.exception is None, r
    assert "Traceback" not in r.stdout + r.stderr, r
    if r.exit_code == 0:
        assert sorted(p.name for p in out.iterdir()) == ["fig3.csv", "fig3.png"], r
    else:
        assert r.exit_code == 2, r
        err = r.stderr.splitlines()
        assert len(err) == 1 and err[0].startswith("imm-ns: error: "), r
        assert not out.exists(), r


# -- kind: unsteady configs (Figs. 7-8 style): the same two promises ------------------------------------
# (adversarial trial: output paths escaping --out, a list as panels[0].quantity, NaN columns without a
# warning, and moment-equation trajectories that ran for more than 600 s were all found by hand first)

UTEXT = """figure: ufuzz
kind: unsteady
description: "fuzz base"
params: {q: 0.5, alpha: 0.5}
xi_ratio: {start: 0.1, stop: 10, num: 9}
panels:
  - {quantity: a2, label: "(a)", label_at: [0.05, 0.05]}
  - {quantity: kappa}
series:
  - {d: 3, theta: 0.5, label: "$\\\\theta=0.5$", style: {color: k, linestyle: "-"}}
  - {d: 2, theta: 1.0, mark_steady: false}
trajectories:
  - {d: 3, theta: 0.5, T0: [0.05, 20], a2_0: [-0.1, 0.3], label: "moment equations"}
simulated:
  - {d: 3, theta: 0.5, T0: [0.05], replicas: 20, particles: 10000, seed: 500}
axes: {xlabel: "$\\\\xi^*/\\\\xi^*_\\\\mathrm{s}$", ylabel: "$a_2$"}
figsize: [6.8, 3.0]
"""
UBASE = yaml.safe_load(UTEXT)
# (with 'simulated' and --no-sim this found `imm-ns plot fig7 --no-sim` drawing DSMC columns it had not computed:
# tests/test_unsteady_scene.py::test_no_sim_draws_unsteady_configs_with_dsmc_entries)
UKEYS = ["figure", "kind", "params", "xi_ratio", "panels", "series", "trajectories", "simulated", "axes", "output",
         "figsize", "description", "q", "alpha", "start", "stop", "num", "d", "theta", "label", "style", "mark_steady",
         "quantity", "label_at", "T0", "a2_0", "replicas", "particles", "seed", "t_end", "xlabel", "ylabel", "color",
         "bogus"]
uscalars = st.one_of(scalars, st.sampled_from([0, 1e-300, 1e-100, 5e-324, 1e-6, 0.999999, 1, 2, 10, 20, 50, 100, 101,
                                               1000, 1e300, "xi_s", "../escaped", "/tmp/imm-ns-fuzz-abs", "..", "a2",
                                               "eta", "eD", "a2_theta", ["a2"], {"a2": 1}]))
uvalues = st.recursive(uscalars, lambda inner: st.one_of(st.lists(inner, max_size=9),
                                                        st.dictionaries(st.sampled_from(UKEYS), inner, max_size=3)),
                       max_leaves=12)


def umutated():
    return mutated_from(UBASE, UKEYS, uvalues)


def _ucheck(r, out, escaped):
    assert not escaped.exists() and not (escaped.parent / "escaped.csv").exists(), "wrote outside --out"
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    assert "Traceback" not in r.stdout + r.stderr
    err = r.stderr.splitlines()
    if r.exit_code == 0:
        files = sorted(p.name for p in out.iterdir())
        assert len(files) == 2 and files[0].endswith(".csv") and files[1] == files[0][:-4] + ".png", files
        from imm_ns.figures.records import parse_csv
        cols = parse_csv((out / files[0]).read_text())[0]
        nan_cols = [c for c, v in cols.items() if any(isinstance(x, float) and x != x for x in v)]
        warned = [ln for ln in err if ln.startswith("imm-ns: warning: ")]
        for c in nan_cols:                       # every NaN column comes with its warning
            assert any(f"column {c} " in ln for ln in warned), (c, r.stderr)
    else:
        assert r.exit_code == 2, r
        assert len(err) == 1 and err[0].startswith("imm-ns: error: "), r.stderr
        assert not out.exists()


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=umutated())
def test_fuzzed_unsteady_config(tmp_path_factory, data):
    tmp = tmp_path_factory.mktemp("ufuzz")
    cfg = tmp / "c.yaml"
    cfg.write_text(yaml.safe_dump(data, allow_unicode=True))
    out = tmp / "sub" / "out"
    r = isolate.run_cli(["plot", "--config", str(cfg), "--out", str(out), "--no-sim"])
    from pathlib import Path
    outside = [p for p in (Path("/tmp/imm-ns-fuzz-abs.csv"), Path("/tmp/imm-ns-fuzz-abs.png")) if p.exists()]
    for p in outside:
        p.unlink()
    assert not outside, outside
    assert not r.timed_out, r
    _ucheck(r, out, tmp / "sub" / "escaped")


@st.composite
def hostile_unsteady(draw):
    text = UTEXT
    kind = draw(st.sampled_from(["number", "integer", "output", "quantity", "count", "grid", "nesting", "unicode"]))
    if kind == "number":
        key = draw(st.sampled_from(["q: 0.5", "alpha: 0.5", "theta: 0.5", "theta: 1.0", "T0: [0.05, 20]",
                                    "a2_0: [-0.1, 0.3]", "start: 0.1", "stop: 10", "d: 3", "d: 2"]))
        value = draw(st.sampled_from(["0", "-0.0", "5e-324", "1e-300", "1e-12", "0.999999999", "1", "1.0000001", "9",
                                      "10", "20", "50", "100", "100.0001", "1000", "1e300", ".nan", ".inf", "-.inf",
                                      "[1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000]", "[]", "[0.5]", "xi_s"]))
        name = key.split(":")[0]
        if key.endswith("]") and not value.startswith("["):
            value = f"[{value}]"
        return text.replace(key, f"{name}: {value}", 1)
    if kind == "integer":
        key = draw(st.sampled_from(["q: 0.5", "theta: 0.5", "num: 9", "d: 3", "seed: 500", "replicas: 20"]))
        digits = draw(st.sampled_from([17, 308, 309, 400, 4301]))
        return text.replace(key, f"{key.split(':')[0]}: 1{'0' * digits}", 1)
    if kind == "output":
        stem = draw(st.sampled_from(["../escaped", "/tmp/imm-ns-fuzz-abs", "..", ".", "a/b", "ok_name", "x" * 101,
                                     "con", "-", "a.b", "~", "$HOME", "..\\\\escaped"]))
        return text + f"output: {yaml.safe_dump(stem).strip().removesuffix('...').strip()}\n"
    if kind == "quantity":
        value = draw(st.sampled_from(["[a2]", "{a2: 1}", "3", "null", "A2", "'a2 '", "true", "[]"]))
        return text.replace("quantity: kappa", f"quantity: {value}", 1)
    if kind == "count":
        n_tr, n_t0, n_a = draw(st.sampled_from([1, 2, 8, 9])), draw(st.sampled_from([1, 8, 9])), draw(st.sampled_from([1, 8]))
        theta = draw(st.sampled_from([0.5, 5, 20, 100]))
        t0 = ", ".join(str(0.05 * (k + 1)) for k in range(n_t0))
        a0 = ", ".join(str(0.1 * k - 0.1) for k in range(n_a))
        body = "trajectories:\n" + f"  - {{d: 3, theta: {theta}, T0: [{t0}], a2_0: [{a0}]}}\n" * n_tr
        start, end = text.index("trajectories:"), text.index("simulated:")
        return text[:start] + body + text[end:]
    if kind == "grid":
        num = draw(st.sampled_from([1, 2, 3, 5000, 5001, 10**7, "1e9", "2.5"]))
        start = draw(st.sampled_from(["1e-4", "9e-5", "0.999999", "1", "0.1"]))
        return text.replace("num: 9", f"num: {num}", 1).replace("start: 0.1", f"start: {start}", 1)
    if kind == "nesting":
        n = draw(st.integers(1, 2000))
        return text.replace("{color: k, linestyle: \"-\"}", "[" * n + "]" * n, 1)
    chars = draw(st.text(st.characters(min_codepoint=0x80, max_codepoint=0x10FFFF, blacklist_categories=["Cs"]),
                         min_size=1, max_size=8))
    return text.replace('description: "', 'description: "' + chars.replace("\\", "").replace('"', ""), 1)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                  HealthCheck.too_slow, HealthCheck.data_too_large])
@given(text=hostile_unsteady())
def test_hostile_unsteady_config(tmp_path_factory, text):
    """Each case in a forked child (tests/isolate.py: 1 GiB more memory, 20 s): exit 0 with its CSV and PNG
    (NaN columns warned), or exit 2 with one line and nothing written, inside or outside --out."""
    tmp = tmp_path_factory.mktemp("uhostile")
    cfg = tmp / "c.yaml"
    cfg.write_text(text)
    out = tmp / "sub" / "out"
    r = isolate.run_cli(["plot", "--config", str(cfg), "--out", str(out), "--no-sim"])
    assert not r.timed_out, r
    from pathlib import Path
    outside = [p for p in (Path("/tmp/imm-ns-fuzz-abs.csv"), Path("/tmp/imm-ns-fuzz-abs.png")) if p.exists()]
    for p in outside:                              # written by a config's absolute 'output' (16e40af): clean up
        p.unlink()
    assert not outside, outside
    _ucheck(r, out, tmp / "sub" / "escaped")


# -- kind: sonine configs (fig9): one line and exit 2, or a CSV and a PNG; never a traceback ---------------

SBASE = yaml.safe_load(find_config("fig9").read_text())
SKEYS = ["figure", "kind", "alpha", "start", "stop", "num", "conditions", "name", "label", "beta", "xi", "replicas",
         "heat_seeds", "eta_seeds", "quantities", "dimensions", "simulated", "validate_imm", "heat_particles",
         "eta_particles", "output", "figsize", "description", "bogus"]
sscalars = st.one_of(scalars, st.sampled_from([0, 0.5, 1, 2, 3, 4, 16, 4096, 5000, "threshold", "kappa_ratio", "mu",
                                               "eta_ratio", "eD", "a2", "../escaped", [2, 3], [0.2], [1, 2], True]))
svalues = st.recursive(sscalars, lambda inner: st.one_of(st.lists(inner, max_size=6),
                                                        st.dictionaries(st.sampled_from(SKEYS), inner, max_size=3)),
                       max_leaves=10)


def smutated():
    return mutated_from(SBASE, SKEYS, svalues)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=smutated())
def test_fuzzed_sonine_config(tmp_path_factory, data):
    tmp = tmp_path_factory.mktemp("sfuzz")
    cfg = tmp / "c.yaml"
    cfg.write_text(yaml.safe_dump(data, allow_unicode=True))
    out = tmp / "sub" / "out"
    r = isolate.run_cli(["plot", "--config", str(cfg), "--out", str(out), "--no-sim"])
    assert not r.timed_out, r
    assert not (tmp / "sub" / "escaped.csv").exists(), "wrote outside --out"
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    assert "Traceback" not in r.stdout + r.stderr
    if r.exit_code == 0:
        files = sorted(p.name for p in out.iterdir())
        assert len(files) == 2 and files[0].endswith(".csv") and files[1] == files[0][:-4] + ".png", files
    else:
        err = r.stderr.splitlines()
        assert r.exit_code == 2 and len(err) == 1 and err[0].startswith("imm-ns: error: "), r.stderr
        assert not out.exists()
