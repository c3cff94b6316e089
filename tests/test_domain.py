"""The documented domain (issue 10, item 10): 2 <= d <= 10^6, 0 <= q <= 100, 0 <= xi*_s <= 1e100.

Outside it: the project's one-line InputError (exit 2 from the command line), never a silent
-inf/NaN. Inside it, at its corners: every quantity of both models agrees with the mpmath
evaluation of ``reference.py`` (written from the paper's defining equations) to 1e-12 relative.
Before the domain existed, xi*_s = 1.5e154 gave mu* = e*_D = -inf with exit 0, and xi*_s = 1e308
gave eta/eta0 = inf (the true value is 1 to 300 digits).
"""
import itertools
import warnings

import mpmath as mp
import numpy as np
import pytest
from click.testing import CliRunner

from imm_ns.cli import main
from imm_ns.errors import InputError
from imm_ns.models.numerics import PoleWarning
from imm_ns.models.state import D_MAX, Q_MAX, XI_MAX, check_params
from imm_ns.models.transport import coefficients

import reference as ref

KEYS = ("a2", "Delta", "a2_theta", "eta", "kappa", "mu", "eD", "eta_ratio", "kappa_ratio")
ALPHA = [0.0, 1e-9, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 1 - 1e-6, 1 - 1e-12]


@pytest.mark.parametrize("kw,needle", [
    (dict(xi=1.5e154), "xi: xi*_s = 1.5e+154 is outside the domain"),
    (dict(xi=1e308), "xi: xi*_s = 1e+308 is outside the domain"),
    (dict(xi=XI_MAX * (1 + 1e-15)), "allowed: 0 <= xi <= 1e+100 or 'threshold'"),
    (dict(d=D_MAX + 1), "allowed: integers 2 <= d <= 1000000"),
    (dict(q=np.nextafter(Q_MAX, np.inf)), "allowed: 0 <= q <= 100"),
])
def test_outside_the_domain_is_a_one_line_error(kw, needle):
    with pytest.raises(InputError, match="outside the domain") as e:
        check_params(**{"d": 3, "q": 0.5, "beta": 0.5, "xi": 1.0, **kw}, where="table")
    msg = str(e.value)
    assert needle in msg and "\n" not in msg and msg.startswith("table: ")
    assert "; allowed: " in msg


@pytest.mark.parametrize("xi", ["1.5e154", "1e163", "1e308"])
def test_table_rejects_huge_xi(xi):
    """The issue's commands: exit 2, one line on stderr, nothing on stdout (was: -inf, exit 0)."""
    r = CliRunner().invoke(main, ["table", "--d", "2", "--xi", xi, "--format", "json"])
    assert r.exit_code == 2, r.output
    err = r.stderr.strip()
    assert err.startswith("imm-ns: error: --xi: ") and "\n" not in err and "allowed:" in err
    assert r.stdout == ""


def test_edges_are_accepted():
    p = check_params(d=D_MAX, q=Q_MAX, beta=0.5, xi=XI_MAX)
    assert (p.d, p.q, p.xi) == (D_MAX, Q_MAX, XI_MAX)


def _close(got, want, rtol=1e-12):
    return abs(got - want) <= rtol * abs(want)


@pytest.mark.parametrize("model,d,q,xi", [
    (m, d, q, xi) for m, d, q, xi in itertools.product(("imm", "ihs"), (2, 3, D_MAX), (0.0, 0.5, Q_MAX),
                                                       ("threshold", 1.0, 1e50, XI_MAX))
    if m == "imm" or q == 0.5])
def test_corners_of_the_domain_match_mpmath(model, d, q, xi):
    """Every quantity within 1e-12 of 120-digit mpmath (120, not 50: at d = 10^6 the reference's own
    ratio of moments (3.12) cancels near alpha = 1); the elastic limit exactly at alpha = 1."""
    beta = 0.0 if xi == "threshold" else 0.5
    with warnings.catch_warnings():      # q = 100: "past a pole" (beyond_pole); asserted finite below
        warnings.simplefilter("ignore", PoleWarning)
        c = coefficients(model, ALPHA + [1.0], d=d, q=q, beta=beta, xi=xi)
    with mp.workdps(120):
        for k, a in enumerate(ALPHA):
            if model == "imm":
                x = ref.imm_rates(a, d)["zeta"] if xi == "threshold" else xi
                want = ref.imm_all(mp.mpf(a), d, q, x)
            else:
                x = ref.ihs_threshold(a, d) if xi == "threshold" else xi
                want = ref.ihs_all(mp.mpf(a), d, x)
            for key in KEYS:
                got = c[key][k]
                assert np.isfinite(got) and _close(got, float(want[key])), (key, a, got, mp.nstr(want[key], 17))
    for key in ("a2", "Delta", "a2_theta", "mu", "eD"):       # alpha = 1: the elastic limit (5.19)
        assert c[key][-1] == 0, key
    assert _close(c["eta_ratio"][-1], 1.0) and _close(c["kappa_ratio"][-1], 1.0)
