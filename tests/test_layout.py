"""The package layout shows the flow, and keeps it: imports go one way (models -> unsteady -> dsmc ->
figures -> studies -> cli), with no cycle between modules; compiled code lives in one file, so numba's
cache cannot keep stale code; no module is much longer than one sitting's reading."""
from __future__ import annotations

import ast
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "src" / "imm_ns"
LAYERS = ["models", "unsteady", "dsmc", "figures", "studies", "cli"]
BASE = {"imm_ns", "imm_ns.errors", "imm_ns.files"}          # below every layer


def _modules():
    out = {}
    for f in PKG.rglob("*.py"):
        rel = f.relative_to(PKG.parent).with_suffix("")
        name = ".".join(rel.parts[:-1] if rel.parts[-1] == "__init__" else rel.parts)
        out[name] = f
    return out


def _imports(name, path):
    """Every imm_ns module ``name`` imports, anywhere in the file (function-level imports too)."""
    pkg = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    mods = _modules()
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            if not base.startswith("imm_ns"):
                continue
            for a in node.names:
                sub = f"{base}.{a.name}"
                found.add(sub if sub in mods else base)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("imm_ns")}
    return {m for m in found if m != name}


def _layer(mod):
    if mod == "imm_ns._entry":                  # the console script: it starts the command line
        return LAYERS.index("cli")
    parts = mod.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else -1


def test_imports_go_one_way():
    bad = []
    for name, path in _modules().items():
        for dep in _imports(name, path):
            if _layer(dep) > _layer(name) and name not in ("imm_ns",):
                bad.append(f"{name} imports {dep}")
    assert not bad, bad


def test_no_import_cycle():
    graph = {name: _imports(name, path) for name, path in _modules().items()}
    graph = {k: {d for d in v if d in graph and not (d == "imm_ns" or k == "imm_ns")} for k, v in graph.items()}
    # Tarjan's strongly connected components
    index, low, stack, on, sccs = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            sccs.append(comp)
    sys.setrecursionlimit(10000)
    for v in graph:
        if v not in index:
            visit(v)
    cycles = [sorted(c) for c in sccs if len(c) > 1]
    assert not cycles, cycles


def test_the_simulator_never_imports_figures_or_records():
    for name, path in _modules().items():
        if name.startswith("imm_ns.dsmc"):
            assert not {d for d in _imports(name, path) if d.startswith(("imm_ns.figures", "imm_ns.studies",
                                                                        "imm_ns.cli"))}, name


def test_compiled_code_lives_in_one_file():
    """numba's cache (cache=True) recompiles a function when its own file changes, not when a file it
    inlines from does (found: shear.conditional_stress and heatflux.sync_state inlined kernel.py's
    functions): every numba function is in dsmc/kernel.py, and kernel.py takes no compiled-in value
    (tables, functions) from another module of the package."""
    users = []
    for name, path in _modules().items():
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef,)) and any(
                    "njit" in ast.dump(d) or "intrinsic" in ast.dump(d) or "jit(" in ast.unparse(d)
                    for d in node.decorator_list):
                users.append((name, node.name))
    assert users and {n for n, _ in users} == {"imm_ns.dsmc.kernel"}, users
    assert _imports("imm_ns.dsmc.kernel", PKG / "dsmc" / "kernel.py") == set()


def test_no_module_much_longer_than_a_sitting():
    """About 400 lines at most; the one exception is the compiled kernel (one file by the rule above)."""
    long = {name: n for name, path in _modules().items()
            if (n := len(path.read_text().splitlines())) > 460 and name != "imm_ns.dsmc.kernel"}
    assert not long, long


STALE = textwrap.dedent("""
    import numpy as np
    from imm_ns.dsmc import kernel
    s = np.zeros((3, 4)); s[:, :3] = [[1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]]; s[:, 3] = 1.0
    kernel.conditional_stress(np.zeros((3, 5)) + s[:, [0, 1, 2, 3, 3]] * [1, 1, 1, 1, 0], kernel.dims(3),
                              0.0, 1.0, 0.0, 0.0, 0.0)
    st = kernel.sync_state
    s2 = s.copy()
    st(s2, kernel.dims(3), 0.0, 1.0, 0.0, 0.0, np.zeros(8, np.uint64) + np.uint64(1))
    print(repr(float(s2[0, 0])))
""")


def test_an_edit_of_the_kernel_is_never_hidden_by_numba_s_cache(tmp_path):
    """Behaviour, not only the rule: compile (and cache) in a copy of the package, edit the mean removal that
    sync_state inlines, run again: the edit shows (with a cross-file inline it did not)."""
    import shutil
    root = tmp_path / "src"
    shutil.copytree(PKG, root / "imm_ns", ignore=shutil.ignore_patterns("__pycache__", "data"))
    env = {**os.environ, "PYTHONPATH": str(root), "NUMBA_CACHE_DIR": str(tmp_path / "nb")}
    run = lambda: subprocess.run([sys.executable, "-c", STALE], env=env, capture_output=True, text=True,  # noqa: E731
                                 timeout=300, cwd=tmp_path)
    first = run()
    assert first.returncode == 0, first.stderr
    assert float(first.stdout) == pytest.approx(-1.0)          # 1 - mean(1, 2, 3): the mean was removed
    kern = root / "imm_ns" / "dsmc" / "kernel.py"
    text = kern.read_text()
    assert "            s[p, c] -= mean[c]" in text
    kern.write_text(text.replace("            s[p, c] -= mean[c]", "            s[p, c] -= 0.0 * mean[c]"))
    second = run()
    assert second.returncode == 0, second.stderr
    assert float(second.stdout) == pytest.approx(1.0), "stale compiled code ran after an edit of kernel.py"


# --- streams ------------------------------------------------------------------------------------------
def test_every_point_run_and_replica_has_its_own_stream():
    """Every DSMC point of every shipped figure has its own seed (identical points, e.g. the heat-flux runs
    Figs. 4-6 share, are one point), and inside a point every shear run and every replica has its own
    seed too, none equal to any point's: no two of them share the event loop's streams. (Found: shear run k
    of point n was seeded seed + n + k, so run 1 of point n and run 0 of point n + 1 started from the same
    state with the same streams, and the d = 2 and 3 panels shared their seeds.) The slope measurements of the
    heat-flux estimator's inputs (fig9) are the exception by design: each measures the populations of a heat
    point's own replicas, so it has that point's seed."""
    from imm_ns.dsmc.rng import child_seed, seed_state
    from imm_ns.figures import simulated
    from imm_ns.figures.kinds import builtin_names, load_builtin
    points, slopes = {}, []
    for name in builtin_names():
        for m in simulated.points(load_builtin(name)):
            if m.kind.startswith("zeta_slope"):          # by design on a heat point's own streams (below)
                slopes.append(m)
                continue
            points[m.key()] = m
    heat_seeds = {m.params.seed for m in points.values() if m.kind == "heat"}
    assert slopes and all(m.params.seed in heat_seeds for m in slopes)
    seeds = {m.params.seed for m in points.values()}
    assert len(points) > 40 and len(seeds) == len(points)
    streams = set()
    for m in points.values():
        inner = {"eta": [("shear run", k) for k in range(3)], "heat": [(w, r) for w in ("steady", "replica")
                                                                       for r in range(32)],
                 "transient": [("transient replica", r) for r in range(20)], "a2": [()]}[m.kind]
        for path in inner:
            s = child_seed(m.params.seed, *path) if path else m.params.seed
            streams.add(tuple(int(w) for w in seed_state(s, 8)))
            assert not path or s not in seeds
    n = sum({"eta": 3, "heat": 64, "transient": 20, "a2": 1}[m.kind] for m in points.values())
    assert len(streams) == n


def test_a_shear_point_seeds_its_runs_apart():
    """The measurement itself: the three shear runs of a point start from different states with different
    streams, and so do the same runs of the neighbouring point of the same series."""
    from imm_ns.dsmc.measurements import Eta
    from imm_ns.figures import simulated
    from imm_ns.figures.kinds import load_builtin
    pts = [m for m in simulated.points(load_builtin("fig3")) if m.params.model == "imm" and m.params.d == 2][:2]
    states = []
    for m in pts:
        m.start()
        states += [(r.gas.st.tobytes(), r.gas.s[:, :2].tobytes()) for r in m.runs]
    assert isinstance(pts[0], Eta) and len({s for s, _ in states}) == 6 and len({v for _, v in states}) == 6
