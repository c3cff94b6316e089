"""Every command and example the README lists runs, from a plain (non-editable) install used in an empty
folder with an empty per-user cache, as a newcomer would (issue 17 item 1: `imm-ns errata` crashed
and no test ran it).

What counts as listed: every line of the README's ```bash blocks, the first column of its command
table, every ```python block, and every `python benchmarks/...` it names. Optional parts ([...]) are
dropped and alternatives (a|b) each run; `my.yaml` is a copy of a shipped config, DIR a new folder.
Commands that take minutes (the full accuracy study, heat-flux runs of 10^5 particles, the benchmark
scripts) are started and interrupted after a few seconds: they must not have failed by then, and must
then stop with exit status 130 (or have finished with 0), with no traceback.
"""
from __future__ import annotations

import os
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
PROBE_S = 4.0                   # seconds a long command runs before it is interrupted
STOP_S = 180.0                  # seconds it may take to stop after that
LONG = ("imm-ns accuracy", "python benchmarks/", "--quantity kappa", "--quantity mu", "--quantity eD",
        "--quantity eta", "--quantity a2")   # the last two run in full (small N) in test_dsmc(_shear).py


def _blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def _expand(cmd):
    """The runnable forms of a listed command: without its optional [...] parts, and with each one that
    needs no value of the user's (--quick, --format markdown, --out DIR, --no-png), each alternative
    a|b|c of one word run, placeholders filled."""
    cmd = cmd.replace("\\|", "|")
    groups = re.findall(r"\[([^\]]*)\]", cmd)
    bare = re.sub(r"\s*\[[^\]]*\]", "", cmd).strip()
    forms = [bare] + [f"{bare} {g}" for g in groups
                      if not re.search(r"\b[A-Z]\b|NAME|--golden|\|", g.replace("DIR", ""))]
    if len(forms) > 1:
        return [c for f in forms for c in _alternatives(f)]
    return _alternatives(bare)


def _alternatives(cmd):
    words = cmd.strip().split()
    alts = [i for i, w in enumerate(words) if "|" in w and not w.startswith(("'", '"'))]
    out = [words]
    for i in alts:
        out = [w[:i] + [a] + w[i + 1:] for w in out for a in words[i].split("|")]
    return [" ".join(w).replace("my.yaml", "my.yaml").replace(" DIR", " outdir") for w in out]


def listed_commands():
    cmds = []
    for block in _blocks("bash"):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            if not line:
                continue
            for part in line.split("&&"):
                part = part.strip()
                if part.startswith(("imm-ns ", "python benchmarks/")):
                    cmds.append(part)
    for row in re.findall(r"^\| `(imm-ns [^`]*)` \|", README, flags=re.M):
        cmds += _expand(row)
    cmds += [m for m in re.findall(r"`(python benchmarks/[^`]*)`", README)]
    seen, out = set(), []
    for c in cmds:
        for e in _expand(c):
            if e not in seen:
                seen.add(e)
                out.append(e)
    return out


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The package built as a wheel and installed (no dependencies: the test environment's are used) into a
    folder of its own: (environment, folder to run in)."""
    base = tmp_path_factory.mktemp("readme")
    wheels, site = base / "wheels", base / "site"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                    str(wheels), str(ROOT)], check=True, capture_output=True)
    (wheel,) = wheels.glob("imm_ns-*.whl")
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)],
                   check=True, capture_output=True)
    work = base / "empty"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("IMM_NS_CACHE", "PYTHONPATH")}
    env.update(PYTHONPATH=str(site), PATH=f"{site / 'bin'}{os.pathsep}{env.get('PATH', '')}",
               XDG_CACHE_HOME=str(base / "user-cache"), NUMBA_CACHE_DIR=str(base / "numba"))
    probe = subprocess.run([sys.executable, "-c", "import imm_ns; print(imm_ns.__file__)"], env=env, cwd=work,
                           capture_output=True, text=True, check=True)
    assert probe.stdout.startswith(str(site)), probe.stdout          # the installed copy, not the repository
    subprocess.run(f"imm-ns config fig3 > my.yaml", shell=True, env=env, cwd=work, check=True)
    return env, work


def _run(cmd, env, cwd):
    long = any(k in cmd for k in LONG) and "--replot" not in cmd   # accuracy --quick: in full in test_accuracy
    if cmd.startswith("python "):
        args = [sys.executable, *shlex.split(cmd)[1:]]
        cwd = ROOT                      # the benchmark scripts live in the repository, not in the package
    elif ">" in cmd:                    # a shell redirection, as typed
        args = cmd
    else:
        args = shlex.split(cmd.replace("outdir", str(cwd / "outdir")))
    proc = subprocess.Popen(args, env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, shell=isinstance(args, str))
    try:
        out, err = proc.communicate(timeout=PROBE_S if long else 600)
    except subprocess.TimeoutExpired:
        if not long:
            os.killpg(proc.pid, signal.SIGKILL)
            raise
        os.killpg(proc.pid, signal.SIGINT)
        try:                            # a first numba compile (LLVM) does not see Ctrl-C until it ends: up
            out, err = proc.communicate(timeout=STOP_S)   # to a minute or two on a loaded machine
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate()
            pytest.fail(f"{cmd}: did not stop within {STOP_S:g} s of Ctrl-C")
        return proc.returncode, out, err, True
    return proc.returncode, out, err, False


COMMANDS = listed_commands()


def test_the_readme_lists_commands():
    assert len(COMMANDS) >= 25 and any(c.startswith("imm-ns errata") for c in COMMANDS), COMMANDS


@pytest.fixture(scope="module")
def ran(installed):
    """Every listed command run once, two at a time (the machine's two cores; each command is a process of
    its own, and the outputs they share are written atomically): {command: result or the exception}."""
    from concurrent.futures import ThreadPoolExecutor
    env, work = installed

    def one(cmd):
        try:
            return _run(cmd, env, work)
        except BaseException as exc:          # pytest.fail, a timeout: re-raised by the command's own test
            return exc
    with ThreadPoolExecutor(max_workers=2) as pool:
        return dict(zip(COMMANDS, pool.map(one, COMMANDS)))


@pytest.mark.parametrize("cmd", COMMANDS)
def test_listed_command_runs_from_a_plain_install(ran, cmd):
    result = ran[cmd]
    if isinstance(result, BaseException):
        raise result
    rc, out, err, interrupted = result
    # a plain script stopped by Ctrl-C may show Python's KeyboardInterrupt traceback; the imm-ns commands never
    stopped_script = interrupted and cmd.startswith("python ") and err.rstrip().endswith("KeyboardInterrupt")
    assert "Traceback" not in err or stopped_script, f"{cmd}\n{err[-3000:]}"
    if interrupted:
        assert rc in (0, 130, -2, 1) and (rc != 1 or "KeyboardInterrupt" in err), f"{cmd}: exit {rc}\n{err[-2000:]}"
    else:
        assert rc == 0, f"{cmd}: exit {rc}\n{err[-2000:]}"


@pytest.mark.parametrize("k", range(len(_blocks("python"))))
def test_listed_python_example_runs(installed, k):
    env, work = installed
    r = subprocess.run([sys.executable, "-c", _blocks("python")[k]], env=env, cwd=work, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]


def test_nothing_lands_in_the_working_folder_but_what_was_asked(installed, ran):
    """After every listed command: the empty folder holds only the outputs the commands named."""
    env, work = installed
    allowed = {"my.yaml", "figures", "outdir", "src", "accuracy-quick"}
    extra = sorted(p.name for p in work.iterdir() if p.name not in allowed)
    assert not extra, extra
