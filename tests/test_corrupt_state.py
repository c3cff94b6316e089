"""Corrupt or concurrent DSMC state, for every measurement kind (issue 10, items 6-7; issue 16): a damaged,
edited or wrong result or checkpoint is never used — it is reported once, moved aside and recomputed — a
result that is not usable is never stored, and two identical runs at once neither collide nor compute twice.
One store and one validation serve every kind, so every case runs for a2, eta, heat, transient, zeta_slope and zeta_slope_steady."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

from imm_ns.dsmc import driver
from imm_ns.dsmc.measurements import A2, Eta, Heat, SteadySlope, Transient, ZetaSlope
from imm_ns.dsmc.params import SimParams
from imm_ns.dsmc.store import MAX_ENTRY_BYTES, Store, _digest, checksum
from imm_ns.errors import RunFailed

P = SimParams("imm", 2, 0.5, 1.0, particles=1000, seed=21)
MAKE = {"a2": lambda: A2(P, {"samples": 1100}), "eta": lambda: Eta(P, {"samples": 1100}),
        "heat": lambda: Heat(P, {"replicas": 16}), "transient": lambda: Transient(P, 0.05, {"replicas": 3}, t_end=2.0),
        "zeta_slope": lambda: ZetaSlope(SimParams("ihs", 2, 0.5, 1.0, particles=1000, seed=21), {"replicas": 14}),
        "zeta_slope_steady": lambda: SteadySlope(SimParams("ihs", 2, 0.5, 1.0, particles=1000, seed=21), {"replicas": 14})}
KINDS = list(MAKE)


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """A valid stored result of each kind: {kind: (its file's text, its values)}."""
    out = {}
    for kind, make in MAKE.items():
        folder = tmp_path_factory.mktemp(kind)
        o = driver.run(make(), folder)
        out[kind] = (Store(folder).path(make()).read_text(), o.entry["values"])
    return out


def _edited(text, resign=False, **changes):
    """The entry with ``changes`` (dotted keys reach into values: values.a2.error), re-signed if asked (a
    valid checksum: only the schema and range checks can catch it)."""
    e = json.loads(text)
    for key, v in changes.items():
        *path, last = key.split(".")
        d = e
        for k in path:
            d = d[k] if k != "*" else next(iter(d.values()))
        if v is DELETE:
            d.pop(last)
        else:
            d[last] = v
    if resign:
        e["checksum"] = checksum(e)
    return json.dumps(e)


DELETE = object()
BIG = 10**400


def _other_point(text):
    e = json.loads(text)
    e["identity"]["params"]["alpha"] = 0.7
    e["checksum"] = checksum(e)
    return json.dumps(e)


CORRUPT = {
    "truncated": lambda t: t[: len(t) // 2],
    "empty": lambda t: "",
    "random bytes": lambda t: os.urandom(300).decode("latin-1"),
    "a list": lambda t: "[]",
    "an empty object": lambda t: "{}",
    "a value edited": lambda t: _edited(t, **{"values.*.value": 123.456}),
    "another point's entry (re-signed)": _other_point,
    "a string value (re-signed)": lambda t: _edited(t, True, **{"values.*.value": "abc"}),
    "a NaN value (re-signed)": lambda t: _edited(t, True, **{"values.*.value": float("nan")}),
    "a zero error (re-signed)": lambda t: _edited(t, True, **{"values.*.error": 0.0}),
    "a negative error (re-signed)": lambda t: _edited(t, True, **{"values.*.error": -1e-3}),
    "the values missing (re-signed)": lambda t: _edited(t, True, values=DELETE),
    "collisions of 400 digits (re-signed)": lambda t: _edited(t, True, collisions=BIG),
    "a 1e400 wall time (re-signed)": lambda t: _edited(t, True, wall_s=BIG),
}


@pytest.mark.parametrize("how", list(CORRUPT))
@pytest.mark.parametrize("kind", KINDS)
def test_corrupt_entry_is_moved_aside_and_recomputed(tmp_path, good, kind, how):
    text, values = good[kind]
    m = MAKE[kind]()
    path = Store(tmp_path).path(m)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(CORRUPT[how](text).encode("latin-1", errors="replace"))
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert Store(tmp_path).load(m) is None
    msgs = [str(x.message) for x in w]
    assert len(msgs) == 1 and "untrustworthy DSMC result" in msgs[0] and "moved aside" in msgs[0], msgs
    assert not path.exists() and len(list(tmp_path.glob(path.name + ".corrupt-*"))) == 1
    again = driver.run(MAKE[kind](), tmp_path)                   # recomputed, bit for bit the same run
    assert not again.cached and again.entry["values"] == values
    assert Store(tmp_path).load(m).entry["values"] == values


def test_a_huge_entry_is_refused_without_reading_it(tmp_path, good):
    """The size cap holds for every kind: a 5 GB (sparse) file is not read into memory."""
    for kind in KINDS:
        m = MAKE[kind]()
        path = Store(tmp_path).path(m)
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "wb") as fh:
            fh.truncate(5 * 2**30)
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            assert Store(tmp_path).load(m) is None
        assert f"larger than {MAX_ENTRY_BYTES} bytes" in str(w[0].message)


def test_simulate_command_survives_a_corrupt_entry(tmp_path, good):
    from click.testing import CliRunner

    from imm_ns.cli import main
    args = ["simulate", "--d", "2", "--xi", "1", "--particles", "1000", "--seed", "21", "--samples", "1100",
            "--cache", str(tmp_path), "--format", "json"]
    m = MAKE["a2"]()
    path = Store(tmp_path).path(m)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(_edited(good["a2"][0], **{"values.a2.value": 123.456}))
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["value"] == good["a2"][1]["a2"]["value"]
    assert sum("imm-ns: warning:" in ln for ln in r.stderr.splitlines()) == 1, r.stderr


def test_an_unusable_result_is_never_stored(tmp_path, monkeypatch):
    """A run whose estimate is not finite ends in RunFailed with its reason, and nothing is stored."""
    m = MAKE["eta"]()
    real = Eta.result

    def nan_result(self):
        r = real(self)
        r["values"]["eta"]["value"] = float("nan")
        return r
    monkeypatch.setattr(Eta, "result", nan_result)
    with pytest.raises(RunFailed, match="eta is not a finite number"):
        driver.run(m, tmp_path)
    assert not list(tmp_path.glob("*.json")) and not list(tmp_path.glob("*.ckpt.npz"))


# --- checkpoints -----------------------------------------------------------------------------------
STOP_AT = {"a2": 200, "eta": 200, "heat": 2, "transient": 1, "zeta_slope": 12, "zeta_slope_steady": 12}


def _checkpoint(tmp_path, kind):
    m = MAKE[kind]()
    assert driver.run(m, tmp_path, stop_after_steps=STOP_AT[kind]) is None
    return Store(tmp_path).path(m, ".ckpt.npz")


def _arrays(ck):
    with np.load(ck) as z:
        return {k: z[k] for k in z.files if k != "digest"}


def _rewrite(ck, fix_digest, **changes):
    arrays = _arrays(ck)
    for k, f in changes.items():
        arrays[k] = f(arrays[k])
    digest = _digest(arrays) if fix_digest else "0" * 64
    with open(ck, "wb") as fh:
        np.savez(fh, digest=np.array(digest), **arrays)


def _flip_byte(ck):
    b = bytearray(ck.read_bytes())
    b[len(b) // 2] ^= 0xFF
    ck.write_bytes(bytes(b))


def _first_float(ck):
    """The name of the first float array of the checkpoint (the particle state or the replica series)."""
    arrays = _arrays(ck)
    return next(k for k in sorted(arrays) if arrays[k].dtype == np.float64 and arrays[k].size > 10)


def _more_done(ck):
    """One more finished replica than the rule allows (the digest made consistent)."""
    arrays = _arrays(ck)
    R = len(arrays["coll"])
    extra = 20 - R
    for k in arrays:
        if k in ("PA", "PB", "PD", "T", "a2", "S", "R1", "R2"):
            arrays[k] = np.concatenate([arrays[k]] + [arrays[k][:1]] * extra)
        elif k in ("coll", "walls", "Tb"):
            arrays[k] = np.concatenate([arrays[k]] + [arrays[k][:1]] * extra)
    with open(ck, "wb") as fh:
        np.savez(fh, digest=np.array(_digest(arrays)), **arrays)


CKPT = {
    "empty": lambda ck: ck.write_bytes(b""),
    "truncated": lambda ck: ck.write_bytes(ck.read_bytes()[:200]),
    "bit flipped": _flip_byte,
    "an array scaled by 1.2 (digest not fixed)": lambda ck: _rewrite(ck, False, **{_first_float(ck): lambda a: a * 1.2}),
    "NaN in the state (digest consistent)": lambda ck: _rewrite(ck, True, **{_first_float(ck): lambda a: a * np.nan}),
    "wrong shape (digest consistent)": lambda ck: _rewrite(ck, True, **{_first_float(ck): lambda a: a[:-1]}),
    "strings (digest consistent)": lambda ck: _rewrite(ck, True, **{_first_float(ck): lambda a: a.astype(str)}),
    "another point's key (digest consistent)": lambda ck: _rewrite(ck, True, meta=lambda a: np.array(
        str(a).replace('"key": "', '"key": "x'))),
}


@pytest.mark.parametrize("how", list(CKPT))
@pytest.mark.parametrize("kind", KINDS)
def test_corrupt_checkpoint_restarts_afresh(tmp_path, good, kind, how):
    ck = _checkpoint(tmp_path, kind)
    CKPT[how](ck)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        o = driver.run(MAKE[kind](), tmp_path)
    msgs = [str(x.message) for x in w]
    assert len(msgs) == 1 and "untrustworthy checkpoint" in msgs[0] and "starting afresh" in msgs[0], msgs
    assert not o.resumed_from and not ck.exists()
    assert o.entry["values"] == good[kind][1]                  # the same as a run never interrupted


@pytest.mark.parametrize("kind", ["heat", "transient", "zeta_slope", "zeta_slope_steady"])
def test_a_checkpoint_with_more_replicas_than_the_rule_is_refused(tmp_path, good, kind):
    """'resumed ... 20 of 16 replicas done' was accepted (review): counts are checked against the rule."""
    ck = _checkpoint(tmp_path, kind)
    _more_done(ck)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        o = driver.run(MAKE[kind](), tmp_path)
    assert len(w) == 1 and "untrustworthy checkpoint" in str(w[0].message)
    assert o.entry["values"] == good[kind][1]


@pytest.mark.parametrize("kind", KINDS)
def test_valid_checkpoint_resumes_and_resim_ignores_it(tmp_path, good, kind):
    _checkpoint(tmp_path, kind)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        o = driver.run(MAKE[kind](), tmp_path)
    assert o.resumed_from and o.entry["values"] == good[kind][1]
    _checkpoint(tmp_path / "again", kind)
    o = driver.run(MAKE[kind](), tmp_path / "again", resim=True)          # --resim: never from a checkpoint
    assert not o.resumed_from and o.entry["values"] == good[kind][1]


# --- two identical runs at once -----------------------------------------------------------------------
@pytest.mark.parametrize("quantity", ["a2", "eta", "kappa"])
def test_concurrent_identical_runs(tmp_path, quantity):
    n = {"a2": "20000", "eta": "2000", "kappa": "2000"}[quantity]
    rule = ["--replicas", "16"] if quantity == "kappa" else ["--samples", "1500"]
    args = [sys.executable, "-m", "imm_ns.cli", "simulate", "--quantity", quantity, "--xi", "1", "--particles", n,
            *rule, "--seed", "77", "--cache", str(tmp_path), "--format", "json"]
    env = {**os.environ, "IMM_NS_CHECKPOINT_EVERY": "3"}
    procs = [subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    results = [json.loads(o) for o, _ in outs]
    assert results[0]["value"] == results[1]["value"]
    assert sorted(r["cached"] for r in results) == [False, True]
    err = "".join(e for _, e in outs)
    assert "cannot write" not in err and "Traceback" not in err
    assert "holds its lock; waiting" in err               # the second waited for the first, then reused it
    assert len(list(tmp_path.glob("*.json"))) == 1 and not list(tmp_path.glob("*.tmp"))
    assert not list(tmp_path.glob("*.lock")), "lock files left behind"
