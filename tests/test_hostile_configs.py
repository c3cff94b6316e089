"""Hostile or broken configs and failing writes (issue 10): each ends in one line
``imm-ns: error: <where>: <what>; allowed: ...``, exit status 2 and nothing written, quickly and
in bounded memory. Every test here failed before the fix (traceback, hang, two lines, wrong file)."""
import copy
import dataclasses
import errno
import os
import subprocess
import sys
import time

import pytest
import yaml
from click.testing import CliRunner

import isolate
from imm_ns import files as records
from imm_ns.figures import kinds as scene_mod
from imm_ns.cli import main
from imm_ns.errors import InputError, OutputError
from imm_ns.figures.kinds import find_config, load_scene
from imm_ns.figures.kinds import parse_config

TEXT = find_config("fig3").read_text().split("# DSMC symbols")[0]   # theory only: the grid may change
BASE = yaml.safe_load(TEXT)
HUGE = "1" + "0" * 400                     # a YAML integer beyond float range


def one_line_error(result, *needles):
    """Exit 2, exactly one stderr line starting 'imm-ns: error: ', no traceback, needles in it."""
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    assert result.exit_code == 2, (result.exit_code, result.output)
    err = result.stderr.splitlines()
    assert len(err) == 1 and err[0].startswith("imm-ns: error: "), result.stderr
    for n in needles:
        assert n in err[0], err[0]
    return err[0]


def plot(cfg, out, *extra):
    return CliRunner().invoke(main, ["plot", "--config", str(cfg), "--out", str(out), *extra])


def small(**changes):
    data = copy.deepcopy(BASE)
    data["alpha"]["num"] = 5
    data.update(changes)
    return data


# -- encodings ---------------------------------------------------------------------------------

@pytest.mark.parametrize("raw,needle", [
    (TEXT.replace("description: \"", "description: \"caf\u00e9 ").encode("latin-1"), "not UTF-8 text: byte 0x"),
    (TEXT.encode("utf-16"), "UTF-16"),
    (TEXT.encode("utf-32"), "UTF-16 or UTF-32"),
    (bytes(range(128, 256)) * 4, "not UTF-8 text: byte 0x80 at line 1, column 1"),
])
def test_config_not_utf8(tmp_path, raw, needle):
    cfg = tmp_path / "enc.yaml"
    cfg.write_bytes(raw)
    line = one_line_error(plot(cfg, tmp_path / "out"), f"{cfg}: ", needle, "allowed: UTF-8")
    assert not (tmp_path / "out").exists(), line


def test_utf8_with_bom_is_read(tmp_path):
    cfg = tmp_path / "bom.yaml"
    cfg.write_bytes(b"\xef\xbb\xbf" + TEXT.encode())
    assert load_scene(cfg).name == "fig3"


# -- nesting, aliases, recursion ---------------------------------------------------------------

@pytest.mark.parametrize("extra", [
    "extra: " + "[" * 600 + "]" * 600 + "\n",                 # flow: RecursionError in PyYAML before
    "extra:\n" + "".join(" " * (i + 1) + f"k{i}:\n" for i in range(600)),   # block indentation
    "extra: " + "[" * 200_000 + "\n",                         # unclosed: PyYAML alone is quadratic here
])
def test_deep_nesting(tmp_path, extra):
    cfg = tmp_path / "deep.yaml"
    cfg.write_text(TEXT + extra)
    t = time.perf_counter()
    one_line_error(plot(cfg, tmp_path / "out"), "nested deeper than 32 levels", "allowed: at most 32")
    assert time.perf_counter() - t < 2


def test_nesting_allowed_up_to_the_limit(tmp_path):
    cfg = tmp_path / "ok.yaml"
    cfg.write_text(TEXT.replace("figure: fig3", "figure: " + "[" * 31 + "]" * 31))   # depth 32: YAML accepts
    with pytest.raises(InputError, match="figure: expected a string"):
        load_scene(cfg)


def laughs(fanout, levels, key="lol"):
    lines = [f"{key}0: &{key}0 [ha]"]
    for i in range(1, levels + 1):
        lines.append(f"{key}{i}: &{key}{i} [" + ", ".join([f"*{key}{i - 1}"] * fanout) + "]")
    return "\n".join(lines) + "\n"


def test_billion_laughs_is_refused_at_once(tmp_path):
    """10 aliases per level, 10 levels: the old repeated-key walk took ~20 min (7 levels: 1 s)."""
    cfg = tmp_path / "lol.yaml"
    cfg.write_text(TEXT + laughs(10, 10))
    t = time.perf_counter()
    one_line_error(plot(cfg, tmp_path / "out"), "expands to more than 100000 YAML nodes", "allowed: at most 100000")
    assert time.perf_counter() - t < 0.5
    cfg.write_text(TEXT.replace('description: "', 'description: *lol9 #"') .replace("figure: fig3", laughs(10, 9) + "figure: fig3"))
    one_line_error(plot(cfg, tmp_path / "out"), "expands to more than")


def test_ordinary_aliases_still_work(tmp_path):
    cfg = tmp_path / "alias.yaml"
    cfg.write_text(TEXT.replace("style: {color: k, linestyle: \"-\"}", "style: &st {color: k, linestyle: \"-\"}")
                   .replace("style: {color: k, linestyle: \"--\"}", "style: *st"))
    s = load_scene(cfg)
    assert s.series[0].style == s.series[1].style == {"color": "k", "linestyle": "-"}


@pytest.mark.parametrize("extra,needle", [
    ("extra: &a [*a]\n", "alias *a (line {n}) refers to the node that contains it"),
    ("extra: &m {x: *m}\n", "refers to the node that contains it"),
    ("extra: *nowhere\n", "refers to no earlier node"),
])
def test_recursive_or_undefined_alias(tmp_path, extra, needle):
    cfg = tmp_path / "rec.yaml"
    cfg.write_text(TEXT + extra)
    one_line_error(plot(cfg, tmp_path / "out"), needle.format(n=len(TEXT.splitlines()) + 1))


def test_repeated_key_found_in_nested_and_aliased_mappings(tmp_path):
    cfg = tmp_path / "dup.yaml"
    cfg.write_text(TEXT.replace("params: {q: 0.5,", "params: {q: 0.5, q: 0.7,"))
    one_line_error(plot(cfg, tmp_path / "out"), "key 'q' appears twice (line 5)")
    cfg.write_text(TEXT + "x: &a {k: 1}\ny: [*a, *a]\n")      # the same mapping used twice: not a repeat
    with pytest.raises(InputError, match="unknown key 'x'"):
        load_scene(cfg)


# -- numbers, sizes ----------------------------------------------------------------------------

@pytest.mark.parametrize("old,new,where", [
    ("q: 0.5", f"q: {HUGE}", "params.q"),
    ("xi: 1.0", f"xi: {HUGE}", "params.xi"),
    ("xi: 1.0", f"xi: -{HUGE}", "params.xi"),
    ("{d: 2,", f"{{d: {HUGE},", "panels[0].d"),
    ("num: 201", f"num: {HUGE}", "alpha.num"),
    ("num: 201", "num: 1" + "0" * 5000, "4300 digits"),       # Python's int() refuses it in PyYAML
])
def test_integer_too_large_for_a_float(tmp_path, old, new, where):
    cfg = tmp_path / "big.yaml"
    cfg.write_text(TEXT.replace(old, new, 1))
    one_line_error(plot(cfg, tmp_path / "out"), where, "allowed: numbers of magnitude below 1.8e308")


def test_config_size_is_bounded(tmp_path):
    cfg = tmp_path / "big.yaml"
    cfg.write_text(TEXT + ("#" * 99 + "\n") * 2700)              # 271 kB of comments: valid YAML
    one_line_error(plot(cfg, tmp_path / "out"), "config larger than 256 KiB", "at most 262144 bytes")
    cfg.write_text(TEXT + ("#" * 99 + "\n") * 2500)              # 251 kB: read
    assert load_scene(cfg).name == "fig3"


def test_dev_zero_is_refused_in_bounded_memory_and_time(tmp_path):
    """A real process, limited to 2 GB of address space and 30 s (the old read ran out of memory)."""
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))

    r = subprocess.run([sys.executable, "-m", "imm_ns.cli", "plot", "--config", "/dev/zero", "--out",
                        str(tmp_path / "out")], capture_output=True, text=True, timeout=30, preexec_fn=limit)
    assert r.returncode == 2, r.stderr[-2000:]
    assert r.stderr.splitlines() == ["imm-ns: error: /dev/zero: config larger than 256 KiB; "
                                     "allowed: a YAML file of at most 262144 bytes"]


@pytest.mark.parametrize("change,needle", [
    ({"alpha": {"start": 0, "stop": 1, "num": 10_000_000}}, "alpha.num: at most 100000 points"),
    ({"alpha": {"start": 0, "stop": 1, "num": 100_000},
      "series": [{"model": "imm", "quantity": "eta_ratio", "column": f"c{k}"} for k in range(10)]},
     "the CSV would hold 2100000 numbers"),
    ({"panels": [{"d": 2 + k} for k in range(9)]}, "panels: 9 entries; allowed: at most 8"),
    ({"series": [{"model": "imm", "quantity": "eta_ratio", "column": f"c{k}"} for k in range(33)]},
     "series: 33 entries; allowed: at most 32"),
    ({"simulated": [{"model": "imm", "alpha": [0.5], "particles": 10**9}]}, "particles: expected an integer in [1000, 10000000]"),
    ({"simulated": [{"model": "imm", "alpha": [0.5], "particles": 10**7}], "panels": [{"d": 100}]},
     "particles x (d + 1) <= 1e+08"),
    ({"simulated": [{"model": "imm", "alpha": [0.5], "seed": 2**64}]}, "seed: expected an integer in [0, 2**63 - 1]"),
    ({"simulated": [{"model": "imm", "alpha": [0.5] * 202}]}, "alpha: 202 entries; allowed: at most 201"),
    ({"description": "x" * 1001}, "description: 1001 characters; allowed: at most 1000"),
])
def test_size_limits(change, needle):
    with pytest.raises(InputError) as exc:
        parse_config(small(**change), "f.yaml")
    assert needle in str(exc.value) and str(exc.value).startswith("f.yaml: ")


def test_limits_allow_the_largest_ordinary_figures():
    s = parse_config(small(alpha={"start": 0, "stop": 1, "num": 100_000}), "f.yaml")
    assert len(s.alpha) == 100_000
    many = [{"model": "imm", "quantity": "eta_ratio", "column": f"c{k}"} for k in range(32)]
    s = parse_config(small(panels=[{"d": 2 + k} for k in range(8)], series=many,
                          alpha={"start": 0, "stop": 1, "num": 7000}), "f.yaml")
    assert len(s.columns()) == 256


# -- labels and drawing ------------------------------------------------------------------------

def test_deeply_nested_mathtext_label(tmp_path):
    label = "$" + "{" * 50 + "x" + "}" * 50 + "$"
    data = small(axes={"xlabel": "x", "ylabel": label})
    cfg = tmp_path / "m.yaml"
    cfg.write_text(yaml.safe_dump(data))
    one_line_error(plot(cfg, tmp_path / "out"), "axes.ylabel: braces or \\left...\\right nested 50 deep",
                   "allowed: at most 10")
    assert not (tmp_path / "out").exists()
    with pytest.raises(InputError, match="nested 15 deep"):
        parse_config(small(panels=[{"d": 2, "label": "$" + "\\left(" * 15 + "x" + "\\right)" * 15 + "$"}]), "f")
    assert parse_config(small(panels=[{"d": 2, "label": "$" + "{" * 10 + "x" + "}" * 10 + "$"}]), "f")


def test_draw_turns_a_mathtext_recursion_into_an_input_error():
    """Behind the scene check (a Scene built in Python): RecursionError was not caught."""
    from imm_ns.figures.kinds import png_bytes
    from imm_ns.figures.kinds import evaluate
    s = parse_config(small(), "f.yaml")
    cols = evaluate(s)[0]
    s = dataclasses.replace(s, ylabel="$" + "{" * 60 + "x" + "}" * 60 + "$")
    with pytest.raises(InputError, match="f.yaml: cannot draw the figure: a label nests too deeply"):
        png_bytes(s, cols)


def test_label_length():
    with pytest.raises(InputError, match=r"series\[0\].label: 201 characters; allowed: at most 200"):
        parse_config(small(series=[{"model": "imm", "quantity": "a2", "label": "x" * 201}]), "f")


def _with_range(tmp_path, key, value):
    """The small config with figsize, the first panel's ylim or the axes' xlim set to ``value``."""
    data = small()
    if key == "ylim":
        data["panels"][0]["ylim"] = value
    elif key == "xlim":
        data["axes"]["xlim"] = value
    else:
        data[key] = value
    cfg = tmp_path / "r.yaml"
    cfg.write_text(yaml.safe_dump(data))
    return cfg


@pytest.mark.parametrize("key,value,needle", [
    ("figsize", [1e-300, 1e-300], "allowed: width in [4, 30] (2 per panel, 2 panels), height in [1.5, 30]"),
    ("figsize", [3.9, 3], "width in [4, 30]"),
    ("figsize", [31, 3], "width in [4, 30]"),
    ("figsize", [6, 1.4], "height in [1.5, 30]"),
    ("ylim", [-1e308, 1e308], "allowed: -1e+100 <= low < high <= 1e+100"),
    ("ylim", [1.0, 1.0 + 1e-12], "high - low at least 1e-09 x max(|low|, |high|)"),
    ("ylim", [0.0, 1e-101], "and 1e-100"),
    ("xlim", [0.0, 3.0], "allowed: -1 <= low < high <= 2"),
    ("xlim", [-1e308, 1e308], "allowed: -1 <= low < high <= 2"),
])
def test_figure_ranges(tmp_path, key, value, needle):
    cfg = _with_range(tmp_path, key, value)
    one_line_error(plot(cfg, tmp_path / "out"), f"{key}: ", needle)     # one line: no matplotlib warning
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("key,value", [("figsize", [4, 1.5]), ("figsize", [30, 30]), ("ylim", [-1e100, 1e100]),
                                       ("ylim", [0.0, 1e-100]), ("xlim", [-1, 2]), ("xlim", [0.5, 0.5 + 1e-8])])
def test_figure_range_limits_draw_cleanly(tmp_path, key, value):
    cfg = _with_range(tmp_path, key, value)
    r = plot(cfg, tmp_path / "out", "--no-sim")
    assert r.exit_code == 0 and r.stderr == "", r.output
    assert (tmp_path / "out" / "fig3.png").stat().st_size > 1000


def test_a_figure_too_small_for_its_legend_is_one_error(tmp_path):
    """32 legend entries in the default 2.9 in: constrained layout collapsed (a warning, then the
    PNG anyway; with 8 panels at 0.5 in matplotlib spun for minutes)."""
    from imm_ns.figures.kinds import png_bytes
    from imm_ns.figures.kinds import evaluate
    data = small(panels=[{"d": 2}],
                 series=[{"model": "imm", "quantity": "eta_ratio", "q": 0.01 * k, "column": f"c{k}"} for k in range(32)])
    s = parse_config(data, "f.yaml")
    with pytest.raises(InputError, match=r"f.yaml: cannot draw the figure: the figure \(3.4 x 2.9 in\) is too small "
                                         r"for its 1 panel\(s\), labels and legend \(32 entries\)"):
        png_bytes(s, evaluate(s)[0])
    tiny = dataclasses.replace(parse_config(small(panels=[{"d": 2 + k} for k in range(8)]), "f"), figsize=(0.5, 0.5))
    t = time.perf_counter()
    with pytest.raises(InputError, match="too small"):
        png_bytes(tiny, evaluate(tiny)[0])
    assert time.perf_counter() - t < 10


# -- writing -----------------------------------------------------------------------------------

def test_disk_full_names_the_target_and_leaves_nothing(tmp_path, monkeypatch):
    real = os.fdopen

    class Full:
        def __init__(self, fh):
            self.fh = fh

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def write(self, data):
            raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(records.os, "fdopen", lambda fd, *a, **k: Full(real(fd, *a, **k)))
    target = tmp_path / "new" / "fig3.csv"
    with pytest.raises(OutputError) as exc:
        records.atomic_write(target, "text")
    assert str(exc.value) == f"{target}: cannot write (No space left on device)"
    assert not (tmp_path / "new").exists()                    # no temporary file, no folder left
    r = CliRunner().invoke(main, ["plot", "fig3", "--out", str(tmp_path / "out")])
    one_line_error(r, f"{tmp_path / 'out' / 'fig3.csv'}: cannot write (No space left on device)")
    assert not (tmp_path / "out").exists()


def test_png_failure_names_the_png_and_writes_no_csv(tmp_path):
    out = tmp_path / "out"
    (out / "fig3.png").mkdir(parents=True)                    # a folder where the PNG goes
    line = one_line_error(CliRunner().invoke(main, ["plot", "fig3", "--out", str(out)]),
                          f"{out / 'fig3.png'}: cannot write")
    assert ".tmp" not in line
    assert sorted(p.name for p in out.iterdir()) == ["fig3.png"]   # no CSV, no temporary file


def test_png_write_error_after_the_csv_leaves_neither(tmp_path, monkeypatch):
    real = os.fdopen

    def fdopen(fd, mode="r", *a, **k):
        if "b" in mode:
            os.close(fd)
            raise OSError(errno.EDQUOT, "Disk quota exceeded")
        return real(fd, mode, *a, **k)

    monkeypatch.setattr(records.os, "fdopen", fdopen)
    out = tmp_path / "out"
    one_line_error(CliRunner().invoke(main, ["plot", "fig3", "fig4", "--out", str(out)]),
                   f"{out / 'fig3.png'}: cannot write (Disk quota exceeded)")
    assert not out.exists()


def test_other_os_errors_are_not_called_write_errors(monkeypatch, tmp_path):
    def unreadable(name):
        raise PermissionError(errno.EACCES, "Permission denied", f"/srv/configs/{name}.yaml")

    monkeypatch.setattr(scene_mod, "load_builtin", unreadable)
    line = one_line_error(CliRunner().invoke(main, ["plot", "fig3", "--out", str(tmp_path / "o")]),
                          "imm-ns: error: /srv/configs/fig3.yaml: Permission denied")
    assert "write" not in line


def test_unreadable_config_is_a_read_error(tmp_path):
    one_line_error(plot(tmp_path, tmp_path / "out"), f"{tmp_path}: cannot read config (Is a directory)")


def test_isolated_runner_bounds_time_and_memory():
    """The fuzz harness itself: a case that allocates too much or runs too long is caught."""
    out = isolate.run_cli(["plot", "fig3", "--no-png", "--out", os.devnull + "/x"], timeout=30)
    assert out.exit_code == 2 and "cannot write" in out.stderr, out
    from imm_ns import cli

    @cli.main.command("hog")
    def hog():
        bytearray(4 << 30)

    @cli.main.command("spin")
    def spin():
        while True:
            pass

    try:
        out = isolate.run_cli(["hog"])
        assert out.exception and out.exception.startswith("MemoryError"), out
        out = isolate.run_cli(["spin"], timeout=1)
        assert out.timed_out and 1 <= out.seconds < 5, out
    finally:
        cli.main.commands.pop("hog")
        cli.main.commands.pop("spin")


def test_stale_temporary_files_of_dead_processes_are_cleaned(tmp_path):
    """Issue 10 item 9: a killed run leaves .<name>.<pid>.<x>.tmp; the next write of that file removes
    it (the owner is dead), keeps a live process's, and removes an old PID-less one."""
    import os
    import subprocess
    import time

    from imm_ns.files import _host, atomic_write
    dead = subprocess.Popen(["true"])
    dead.wait()
    h = _host()
    target = tmp_path / "fig1.csv"
    stale = tmp_path / f".fig1.csv.{h}-{dead.pid}.abc12345.tmp"
    live = tmp_path / f".fig1.csv.{h}-{os.getppid()}.def45678.tmp"
    elsewhere = tmp_path / f".fig1.csv.otherhost-{dead.pid}.abc12345.tmp"     # a shared folder: not ours to judge
    huge = tmp_path / ".fig1.csv.99999999999999999999.abc12345.tmp"           # review: once an OverflowError
    old = tmp_path / ".fig1.csv.ghi78901.tmp"
    young = tmp_path / ".fig1.csv.jkl01234.tmp"
    users = tmp_path / ".fig1.csv.backup.tmp"                                  # not of our shape: never touched
    other = tmp_path / f".fig2.csv.{h}-{dead.pid}.abc12345.tmp"
    for f in (stale, live, elsewhere, huge, old, young, users, other):
        f.write_text("partial")
    for f in (old, users):
        os.utime(f, (time.time() - 7200, time.time() - 7200))
    atomic_write(target, "x\n")
    assert target.read_text() == "x\n"
    assert not stale.exists() and not old.exists()
    assert all(f.exists() for f in (live, elsewhere, huge, young, users, other))
