"""Corrupt or concurrent DSMC state (issue 10, items 6-7): a damaged or wrong cache entry or
checkpoint is never used — it is reported once, moved aside and recomputed — and two identical runs
at once neither collide nor compute twice."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

from imm_ns.dsmc import cache
from imm_ns.dsmc.simulate import SimParams, Simulation
from imm_ns.dsmc.sweep import run_point, stopping_rule

P = SimParams("imm", 2, 0.5, 1.0, particles=1000, seed=21)
RULE = stopping_rule(samples=1100)


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """A valid stored result of P (its file's text) and the result itself."""
    folder = tmp_path_factory.mktemp("good")
    res = run_point(P, RULE, folder)
    path, _ = cache.paths(P, RULE, folder)
    return path.read_text(), res


def _edited(text, **changes):
    e = json.loads(text)
    e.update(changes)
    return json.dumps(e)


def _other_point_entry(text):
    """A valid entry of another point (its own checksum right), filed under P's key."""
    e = json.loads(text)
    e.pop("checksum")
    stopping = e.pop("stopping")
    e["params"] = {**e["params"], "alpha": 0.7}
    return json.dumps(cache.entry(e, stopping))


CORRUPT = {
    "truncated": lambda t: t[: len(t) // 2],
    "empty": lambda t: "",
    "random bytes": lambda t: os.urandom(300).decode("latin-1"),
    "a list": lambda t: "[]",
    "an empty object": lambda t: "{}",
    "a2 not a number": lambda t: _edited(t, a2="abc"),
    "a2 edited": lambda t: _edited(t, a2=123.456),
    "another point's entry": _other_point_entry,
}


@pytest.mark.parametrize("how", list(CORRUPT))
def test_corrupt_cache_entry_is_moved_aside_and_recomputed(tmp_path, good, how):
    text, res = good
    path, _ = cache.paths(P, RULE, tmp_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(CORRUPT[how](text).encode("latin-1", errors="replace"))
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert cache.load(P, RULE, tmp_path) is None
    msgs = [str(x.message) for x in w]
    assert len(msgs) == 1 and "untrustworthy DSMC cache entry" in msgs[0] and "moved aside" in msgs[0], msgs
    assert not path.exists() and len(list(tmp_path.glob(path.name + ".corrupt-*"))) == 1
    again = run_point(P, RULE, tmp_path)                   # recomputed, bit for bit the same run
    assert again["a2"] == res["a2"] and cache.load(P, RULE, tmp_path)["a2"] == res["a2"]


def test_simulate_command_survives_a_corrupt_entry(tmp_path, good):
    from click.testing import CliRunner

    from imm_ns.cli import main
    args = ["simulate", "--d", "2", "--xi", "1", "--particles", "1000", "--seed", "21", "--samples", "1100",
            "--cache", str(tmp_path), "--format", "json"]
    path, _ = cache.paths(P, RULE, tmp_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(_edited(good[0], a2=123.456))
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["a2"] == good[1]["a2"]
    assert sum("imm-ns: warning:" in ln for ln in r.stderr.splitlines()) == 1, r.stderr


# --- checkpoints -----------------------------------------------------------------------------------
def _checkpoint(tmp_path):
    ck = tmp_path / "c.ckpt.npz"
    assert Simulation(P, checkpoint=ck).run(max_samples=1100, stop_after_chunks=200) is None
    return ck


def _rewrite(ck, fix_digest, **changes):
    with np.load(ck) as z:
        arrays = {k: z[k] for k in z.files if k != "digest"}
    arrays.update(changes)
    digest = Simulation._digest(arrays) if fix_digest else "0" * 64
    with open(ck, "wb") as fh:
        np.savez(fh, digest=np.array(digest), **arrays)


def _get(ck, name):
    with np.load(ck) as z:
        return z[name]


def _flip_byte(ck):
    b = bytearray(ck.read_bytes())
    b[len(b) // 2] ^= 0xFF
    ck.write_bytes(bytes(b))


CKPT = {
    "empty": lambda ck: ck.write_bytes(b""),
    "truncated": lambda ck: ck.write_bytes(ck.read_bytes()[:200]),
    "bit flipped": _flip_byte,
    "scaled velocities": lambda ck: _rewrite(ck, False, s=_get(ck, "s") * 1.01),
    "wrong shape (digest consistent)": lambda ck: _rewrite(ck, True, s=_get(ck, "s")[:-1]),
    "wrong dtype (digest consistent)": lambda ck: _rewrite(ck, True, st=_get(ck, "st").astype(np.int64)),
    "NaN samples (digest consistent)": lambda ck: _rewrite(ck, True, a2s=_get(ck, "a2s") * np.nan),
    "bad generator state (digest consistent)": lambda ck: _rewrite(ck, True, rng=np.array('{"bit_generator": 1}')),
    "p_acc zero (digest consistent; review)": lambda ck: _rewrite(ck, True, scalars=_get(ck, "scalars") * [1, 1, 1, 0, 1, 1, 1, 1]),
    "string samples (digest consistent; review)": lambda ck: _rewrite(ck, True, a2s=_get(ck, "a2s").astype(str),
                                                                      Ts=_get(ck, "Ts").astype(str)),
}


@pytest.mark.parametrize("how", list(CKPT))
def test_corrupt_checkpoint_restarts_afresh(tmp_path, good, how):
    ck = _checkpoint(tmp_path)
    CKPT[how](ck)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        sim = Simulation(P, checkpoint=ck)
    msgs = [str(x.message) for x in w]
    assert len(msgs) == 1 and "untrustworthy checkpoint" in msgs[0] and "starting afresh" in msgs[0], msgs
    assert sim.resumed_from is None and not ck.exists()
    assert sim.run(max_samples=1100)["a2"] == good[1]["a2"]          # the same as a run never interrupted


def test_valid_checkpoint_still_resumes(tmp_path, good):
    ck = _checkpoint(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim = Simulation(P, checkpoint=ck)
    assert sim.resumed_from["samples"] == 200
    assert sim.run(max_samples=1100)["a2"] == good[1]["a2"]


# --- two identical runs at once -----------------------------------------------------------------------
def test_concurrent_identical_runs(tmp_path):
    args = [sys.executable, "-m", "imm_ns.cli", "simulate", "--particles", "20000", "--samples", "1500",
            "--seed", "77", "--cache", str(tmp_path), "--format", "json"]
    env = {**os.environ, "IMM_NS_CHECKPOINT_EVERY": "3"}
    procs = [subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    results = [json.loads(o) for o, _ in outs]
    assert results[0]["a2"] == results[1]["a2"]
    assert sorted(r["cached"] for r in results) in ([False, True], [False, False])
    err = "".join(e for _, e in outs)
    assert "cannot write" not in err and "Traceback" not in err
    assert "holds its lock; waiting" in err               # the second waited for the first, then reused it
    assert len(list(tmp_path.glob("*.json"))) == 1 and not list(tmp_path.glob("*.tmp"))


@pytest.mark.parametrize("text", ["[]", "{", '{"checksum": "x"}'])
def test_corrupt_transient_and_shear_entries_are_ignored(tmp_path, text):
    """Review finding: a non-object transient entry crashed plot fig7. Now: one warning, not used."""
    from imm_ns.dsmc.cache import read_checked
    (tmp_path / "transient-x.json").write_text(text)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert read_checked("transient-x.json", {"d": 3}, tmp_path) is None
    assert len(w) == 1 and "untrustworthy" in str(w[0].message)
