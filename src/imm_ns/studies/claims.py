"""The claims ledger: each qualitative statement of the paper about its results, checked.

Every claim is evaluated under the implemented (derived) formulas; a claim that does not hold is
reported as a finding, with the numbers. ``imm-ns claims`` prints the ledger; ``docs/claims.md``
is generated from it (``imm-ns claims --format markdown > docs/claims.md``).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from imm_ns.models import ihs, imm
from imm_ns.errors import MissingResultError
from imm_ns.models.transport import coefficients

GRID = np.linspace(0.0, 1.0, 1001)


@dataclass
class Claim:
    id: str
    where: str
    sentence: str
    check: str
    evidence: str
    holds: bool

    def __post_init__(self):
        self.holds = None if self.holds is None else bool(self.holds)    # None: could not be checked

    @property
    def verdict(self):
        return {True: "holds", False: "DOES NOT HOLD", None: "NOT CHECKED"}[self.holds]


def _fmt(x):
    return f"{x:.4g}"


@lru_cache(maxsize=None)
def _steady(model, d, **kw):
    """Coefficients on GRID, computed once per parameter set for the whole ledger (read-only)."""
    return coefficients(model, GRID, d=d, **kw)


def threshold_values():
    th = {d: imm.cooling_rate(GRID, d) for d in (2, 3)}
    ihs_max = {d: float(ihs.threshold_noise(0.0, d)) for d in (2, 3)}
    values_ok = abs(th[3][0] - 1 / 6) < 1e-15 and abs(th[2][0] - 1 / 4) < 1e-15
    is_min = all(th[d][0] == th[d].min() for d in (2, 3))
    return Claim(
        "C1", "Sec. III, below (3.9.1)",
        "the smallest value of xi*_th(alpha) = zeta*_s is 1/6 for d = 3 (at alpha = 0) and 1/4 for d = 2",
        "zeta*_s(alpha) of (2.12.1) over alpha in [0, 1] (IMM; IHS: zeta*_s of (b6) at its self-consistent a2)",
        f"IMM zeta*_s(0) = {_fmt(th[3][0])} (d=3), {_fmt(th[2][0])} (d=2): the values are right, but zeta*_s decreases "
        f"with alpha to 0 at alpha = 1, so they are the LARGEST thresholds (xi*_s >= 1/2d gives a steady state at "
        f"every alpha), not the smallest. IHS at alpha = 0: {_fmt(ihs_max[3])} (d=3), {_fmt(ihs_max[2])} (d=2)",
        values_ok and is_min)


def a2_magnitudes():
    m, h = _steady("imm", 3, xi=0.62)["a2"], _steady("ihs", 3, xi=0.62)["a2"]
    inner = GRID < 1
    ihs_larger = np.abs(h[inner]) > np.abs(m[inner])
    return Claim(
        "C2", "Sec. III, Fig. 1 text",
        "the homogeneous state of IHS deviates from the Gaussian more than that of IMM (the text says "
        "'IHS ... than ... IHS'; the contrast with free cooling, where IMM's |a2| is much larger, implies this reading)",
        "|a2,s(IHS, b7)| > |a2,s(IMM, 3.13)| at d = 3, xi*_s = 0.62, alpha in [0, 1)",
        f"IHS larger at {int(ihs_larger.sum())} of {int(inner.sum())} alpha; at alpha = 0.5: IMM {_fmt(m[500])}, "
        f"IHS {_fmt(h[500])}; max IMM {_fmt(m.max())}, max |IHS| {_fmt(np.abs(h).max())}",
        bool(ihs_larger.all()))


def delta_difference():
    out = []
    for d in (2, 3):
        m = _steady("imm", d, beta=0.0, xi="threshold")["Delta"]
        h = _steady("ihs", d, beta=0.0, xi="threshold")["Delta"]
        span = max(m.max(), h.max()) - min(m.min(), h.min())
        hi = GRID >= 0.6
        diff_hi = np.abs(m - h)[hi].max()
        out.append((d, diff_hi, span, np.abs(m - h)[0]))
    ok = all(dh <= 0.05 * span for _, dh, span, _ in out)
    ev = "; ".join(f"d={d}: max |Delta_IMM - Delta_IHS| on [0.6, 1] = {_fmt(dh)} = {_fmt(dh / sp)} of the plotted "
                   f"range {_fmt(sp)}, at alpha = 0: {_fmt(d0)}" for d, dh, sp, d0 in out)
    return Claim(
        "C3", "Sec. V, Fig. 2 text",
        "the discrepancies between IMM and IHS in Delta are very small for alpha >~ 0.6 and increase as alpha decreases",
        "max over alpha >= 0.6 of |Delta_IMM (4.17) - Delta_IHS (b8)| below 5 % of the range of Delta in the figure",
        ev, ok)


def ihs_lines_overlap():
    out = []
    for d in (2, 3):
        c = _steady("ihs", d, beta=0.0, xi="threshold")
        span = np.ptp(np.concatenate([c["Delta"], _steady("imm", d, beta=0.0, xi="threshold")["Delta"]]))
        out.append((d, np.abs(c["Delta"] - c["Delta_quadratic"]).max(), span))
    ok = all(dm <= 0.01 * sp for _, dm, sp in out)
    return Claim(
        "C4", "Fig. 2 caption",
        "the two IHS lines (GCV13 and GMT12) overlap in the whole interval",
        "max |Delta(b8) - Delta(quadratic term kept)| below 1 % of the plotted range (the GMT12 formula itself is "
        "not available; see docs/ihs_delta_quadratic.md)",
        "; ".join(f"d={d}: {_fmt(dm)} ({_fmt(dm / sp)} of range)" for d, dm, sp in out), ok)


def viscosity_trend():
    ok, parts = True, []
    for d in (2, 3):
        m, h = _steady("imm", d)["eta_ratio"], _steady("ihs", d)["eta_ratio"]
        mono = np.all(np.diff(m) < 0) and np.all(np.diff(h) < 0)
        faster = np.all(m[GRID < 1] > h[GRID < 1])
        ok &= bool(mono and faster)
        parts.append(f"d={d}: at alpha=0 IMM {_fmt(m[0])}, IHS {_fmt(h[0])}; both decrease with alpha: {bool(mono)}; "
                     f"IMM above IHS for all alpha<1: {bool(faster)}")
    return Claim(
        "C5", "Sec. V, Figs. 3 text",
        "the shear viscosity increases with inelasticity, and this increase is faster for IMM",
        "eta*_s/eta*_s,0 strictly decreasing in alpha for both models, and IMM > IHS for alpha < 1 "
        "(beta = 1/2, xi*_s = 1, q = 1/2)", "; ".join(parts), ok)


def conductivity_shape():
    ihs_parts, imm_parts, ihs_nonmono, imm_mono = [], [], True, True
    for d in (2, 3):
        m, h = _steady("imm", d)["kappa_ratio"], _steady("ihs", d)["kappa_ratio"]
        kmin = int(np.argmin(h))
        has_min = 0 < kmin < len(GRID) - 1 and h[kmin] < 1 - 1e-12
        ihs_nonmono &= bool(has_min)
        imm_mono &= bool(np.all(np.diff(m) < 0))
        ihs_parts.append(f"d={d}: IHS min {_fmt(h[kmin])} at alpha = {_fmt(GRID[kmin])} (below 1: {bool(has_min)})")
        imm_parts.append(f"d={d}: IMM from {_fmt(m[0])} at alpha = 0 to {_fmt(m[-1])} at alpha = 1, strictly "
                         f"decreasing: {bool(np.all(np.diff(m) < 0))}")
    return [
        Claim("C6", "Sec. V, Fig. 4 text",
              "kappa*_s/kappa*_s,0 of IHS is non-monotonic: it first decreases as alpha decreases from 1, reaches a "
              "minimum, then increases", "an interior minimum of the IHS ratio below its elastic value 1",
              "; ".join(ihs_parts), ihs_nonmono),
        Claim("C7", "Sec. V, Fig. 4 text",
              "kappa*_s/kappa*_s,0 of IMM always increases with inelasticity",
              "IMM ratio strictly decreasing in alpha", "; ".join(imm_parts), imm_mono)]


def mu_small():
    parts, ok = [], True
    for d in (2, 3):
        for model in ("imm", "ihs"):
            c = _steady(model, d)
            r = np.max(np.abs(c["mu"]) / c["kappa"])
            ok &= bool(r < 0.25)
            parts.append(f"{model.upper()} d={d}: max mu*/kappa* = {_fmt(r)}")
    return Claim(
        "C8", "Sec. V, Fig. 5 text",
        "both models predict mu*_s much smaller than the thermal conductivity",
        "max over alpha of mu*_s/kappa*_s below 0.25 (the ratio of the two heat-flux terms per unit "
        "T grad n / (n grad T))", "; ".join(parts), ok)


def differences_grow():
    parts, grows, more_2d = [], True, True
    for q_ in ("eta_ratio", "kappa_ratio", "mu", "eD"):
        rel = {}
        for d in (2, 3):
            m, h = _steady("imm", d)[q_], _steady("ihs", d)[q_]
            rel[d] = np.abs(m - h)
            # grows with inelasticity: the difference at alpha is below that at every smaller alpha (coarse grid)
            coarse = rel[d][::100]
            grows &= bool(np.all(np.diff(coarse) <= 1e-15))
        at = {d: rel[d][GRID <= 0.5].max() for d in (2, 3)}
        more_2d &= bool(at[2] > at[3])
        parts.append(f"{q_}: max |IMM-IHS| for alpha<=0.5: d=2 {_fmt(at[2])}, d=3 {_fmt(at[3])}")
    return Claim(
        "C9", "Sec. V, Figs. 3-6 text",
        "the quantitative differences between IMM and IHS increase with inelasticity, especially in two dimensions",
        "|IMM - IHS| non-increasing in alpha (alpha = 0, 0.1, ..., 1) for eta ratio, kappa ratio, mu*, eD*, and "
        "larger for d = 2 than d = 3", "; ".join(parts) + f"; monotonic: {grows}; larger in d=2: {more_2d}",
        grows and more_2d)


def elastic_limit():
    worst = 0.0
    for model in ("imm", "ihs"):
        for d in (2, 3, 5):
            for xi in (0.3, 1.0, 10.0):
                c = coefficients(model, [1.0], d=d, xi=xi)
                worst = max(worst, abs(c["eta_ratio"][0] - 1), abs(c["kappa_ratio"][0] - 1),
                            abs(c["mu"][0]), abs(c["eD"][0]), abs(c["a2"][0]), abs(c["Delta"][0]))
    return Claim(
        "C10", "Sec. V, Eq. (5.19)",
        "for elastic collisions mu*_s = eD* = 0 and eta*_s, kappa*_s reduce to eta*_s,0, kappa*_s,0",
        "alpha = 1 for both models, d = 2, 3, 5, xi*_s = 0.3, 1, 10",
        f"largest deviation from the stated values: {worst:.2g}", worst < 1e-14)


def free_cooling_limit():
    a = np.linspace(0.0, 1.0, 11)
    d, q = 3, 0.5
    z, a2 = imm.cooling_rate(a, d), imm.kurtosis_free_cooling(a, d)
    c = 2 * (d - 1) / (d * (d + 2))
    lam = -z                                         # Lambda* = xi* - 2 gamma* - zeta* with xi* = gamma* = 0
    kappa = c * (1 + 2 * a2) / (lam * (1 - q) + lam - q * z + imm.nu_2_1(a, d))     # (5.5)
    eta = 2 / (d + 2) / (lam * (1 - q) + imm.nu_0_2(a, d))                           # (5.4)
    err = max(np.max(np.abs(imm.shear_viscosity_free_cooling(a, d, q) / eta - 1)),
              np.max(np.abs(imm.thermal_conductivity_free_cooling(a, d) / kappa - 1)))
    poles = {dd: imm.free_cooling_poles(dd, q)["kappa"] for dd in (2, 3)}
    return Claim(
        "C11", "Sec. V, Eqs. (5.11)-(5.13)",
        "for the freely cooling gas (gamma* = xi* = 0), Lambda* = -zeta*, eD* = 0 and (5.4)-(5.6) give (5.11)-(5.13)",
        "(5.4)-(5.6), (5.10) solved with Lambda* = -zeta*, xi* = 0 (also tested for d = 2..5, q = 0, 1/2, 1 in "
        "tests/test_imm.py)",
        f"largest relative difference {err:.2g}; note (5.12)-(5.13) diverge at alpha = (4-d)/3d: {poles}", err < 1e-13)


def stochastic_limit():
    a = np.linspace(0, 1, 101)
    derived = np.max(np.abs(imm.kurtosis_steady(a, 3, imm.cooling_rate(a, 3)) - imm.kurtosis_stochastic(a, 3)))
    printed = np.max(np.abs(imm.kurtosis_steady_printed(a, 3, imm.cooling_rate(a, 3)) - imm.kurtosis_stochastic(a, 3)))
    fc = np.max(np.abs(imm.kurtosis_steady_printed(a, 3, 0.0) - imm.kurtosis_free_cooling(a, 3)))
    return Claim(
        "C12", "Sec. III, below (3.13)",
        "(3.13) yields (3.14) at xi*_s = zeta*_s, and the free-cooling a2 of IMM at xi*_s = 0",
        "both equalities of (3.13): the ratio of moments (used) and the printed closed form",
        f"ratio form: max |diff| vs (3.14) {derived:.2g}; printed closed form: {_fmt(printed)} vs (3.14), "
        f"{_fmt(fc)} vs free cooling (errata E1)", derived < 1e-15 and printed < 1e-15)


def dsmc_agreement(cache=None):
    """Fig. 1 text: the DSMC data agree with (3.13) for IMM and with (b7) for IHS, even at small alpha.

    Judged against the error bars: C13 for IMM, where (3.13) is exact, so z = (DSMC - theory)/error is
    standard normal (the rule of every validation, ``dsmc.estimate.z_rule``: max |z| and mean z^2 below
    their 1 % false-alarm limits for the number of values; "|z| < 2 at every point" would fail 35 % of the
    time over 9 points for a perfect simulator); C14 for IHS, where (b7) is the first Sonine approximation:
    agreement means the same rule, so a resolved difference is a finding.
    """
    from imm_ns.dsmc.estimate import z_rule, z_rule_words
    from imm_ns.figures.kinds import evaluate
    from imm_ns.figures.kinds import load_builtin
    where, check = "Sec. III, Fig. 1 text", "Fig. 1's DSMC (N = 10^5, error ~5e-5), judged by its error bars: " \
                                          f"{z_rule_words(9)}, z = (DSMC - theory)/error"
    sentences = {"imm": "the simulation data show excellent agreement with (3.13) for IMM, even for quite small alpha",
                 "ihs": "the simulation data show excellent agreement with the first Sonine (b7) for IHS, even for "
                        "quite small alpha"}
    try:
        cols, _ = evaluate(load_builtin("fig1"), sim="cache", cache=cache)
    except MissingResultError as exc:            # results neither shipped nor cached: say so, do not simulate
        return [Claim(cid, where, sentences[m], check, f"not checked: {exc}", None)
                for cid, m in (("C13", "imm"), ("C14", "ihs"))]
    a = cols["alpha"]
    out = []
    for cid, model in (("C13", "imm"), ("C14", "ihs")):
        y, e, th = cols[f"a2_dsmc_{model}_d3"], cols[f"a2_dsmc_{model}_d3_err"], cols[f"a2_{model}_d3"]
        k = np.isfinite(y)
        z = (y[k] - th[k]) / e[k]
        worst = int(np.argmax(np.abs(z)))
        ok = z_rule(z)
        evidence = (f"{int(k.sum())} points; worst z = {z[worst]:+.2f} at alpha = {a[k][worst]:g} (DSMC - theory = "
                    f"{y[k][worst] - th[k][worst]:+.2e} +- {e[k][worst]:.1e}); mean z^2 = {np.mean(z**2):.2f}; "
                    f"points beyond 3 sigma: {', '.join(f'{x:g}' for x in a[k][np.abs(z) >= 3]) or 'none'}")
        if model == "ihs" and not ok:
            evidence += (" (the first Sonine approximation is resolved to be low at strong dissipation, by about "
                         f"{-100 * (th[k][worst] - y[k][worst]) / y[k][worst]:.1f} % at the worst point)")
        out.append(Claim(cid, where, sentences[model], check, evidence, ok))
    return out


def _z_summary(z, labels):
    from imm_ns.dsmc.estimate import z_limits
    z = np.asarray(z, float)
    w = int(np.argmax(np.abs(z)))
    zmax, msq = z_limits(len(z))
    return (f"{len(z)} values; worst z = {z[w]:+.2f} ({labels[w]}); mean z^2 = {np.mean(z**2):.2f} (limits for "
            f"{len(z)} values: |z| < {zmax:.2f}, mean z^2 < {msq:.2f}); beyond 3 sigma: "
            f"{', '.join(lab for lab, x in zip(labels, z) if abs(x) >= 3) or 'none'}")


def transport_dsmc(cache=None):
    """Beyond the paper's figures: its transport coefficients against DSMC measurements of them.

    C15 (IMM, Sec. I: "we determine the exact forms of ... eta, kappa ... and mu"): the 14 validation points
    of kappa*, mu* (dsmc/measurements/heat.py) and the IMM eta points of Fig. 3, by the z rule of C13. C16 (IHS,
    Appendix B, first Sonine approximation, the dashed lines of Figs. 3-5): the IHS DSMC points of Figs. 3-5
    by the same rule; a resolved difference is a finding about the approximation, reported with its size."""
    from imm_ns.dsmc.measurements.heat import Heat, validation_points
    from imm_ns.dsmc.store import Store
    from imm_ns.figures.kinds import evaluate
    from imm_ns.figures.kinds import load_builtin
    from imm_ns.dsmc.estimate import z_rule
    check = "DSMC measurements of the coefficients themselves (docs/dsmc_transport.md, docs/dsmc_heatflux.md), " \
            "judged by their replica-calibrated error bars: max |z| and mean z^2 below their 1 % false-alarm " \
            "limits for the number of values (dsmc.estimate.z_limits)"
    s15 = "the exact forms of eta*_s, kappa*_s, mu*_s and e_D* of driven IMM, Eqs. (5.14)-(5.17)"
    s16 = ("the IHS coefficients eta*_s, kappa*_s, mu*_s, e_D* of Appendix B (first Sonine approximation), "
           "Eqs. (b1)-(b3), (b11)")
    cols, missing = {}, []
    for fig in ("fig3", "fig4", "fig5", "fig6"):
        try:
            cols[fig] = evaluate(load_builtin(fig), sim="cache", cache=cache)[0]
        except MissingResultError as exc:
            missing.append(str(exc))
    z15, l15 = [], []
    store = Store(cache)
    for p in validation_points():
        o = store.load(Heat(p))
        if o is None:
            missing.append(f"heat-flux validation point d={p.d} alpha={p.alpha:g} xi={p.xi:g} q={p.q:g}")
            continue
        for q_ in ("kappa", "mu", "eD"):
            v = o.entry["values"][q_]
            z15.append((v["value"] - v["theory"]) / v["error"])
            l15.append(f"{q_} d={p.d} alpha={p.alpha:g} xi={p.xi:g} q={p.q:g}")
    z16, l16, rel16 = [], [], []
    for model, zs, ls in (("imm", z15, l15), ("ihs", z16, l16)):
        for fig, q_ in (("fig3", "eta_ratio"), ("fig4", "kappa_ratio"), ("fig5", "mu"), ("fig6", "eD")):
            if fig not in cols:
                continue
            c = cols[fig]
            for d in (2, 3):
                y, e = c.get(f"{q_}_dsmc_{model}_d{d}"), c.get(f"{q_}_dsmc_{model}_d{d}_err")
                th = c.get(f"{q_}_{model}_d{d}")
                if y is None or th is None:
                    continue
                k = np.isfinite(y)
                for a, yy, ee, tt in zip(c["alpha"][k], y[k], e[k], th[k]):
                    zs.append((yy - tt) / ee)
                    ls.append(f"{q_} d={d} alpha={a:g}")
                    if model == "ihs" and q_ != "eD":      # e_D* is near 0: a relative difference means little
                        rel16.append((abs(yy / tt - 1), f"{q_} d={d} alpha={a:g}: DSMC {yy:.4g} +- {ee:.2g}, "
                                                         f"(b) {tt:.4g}"))
    out = []
    for cid, sentence, zs, ls in (("C15", s15, z15, l15), ("C16", s16, z16, l16)):
        if missing and not zs:
            out.append(Claim(cid, "Sec. I; Appendix B" if cid == "C16" else "Sec. I, Sec. V", sentence, check,
                             "not checked: " + "; ".join(missing[:3]), None))
            continue
        ev = _z_summary(zs, ls)
        ok = z_rule(zs)
        if cid == "C16" and rel16:
            big = max(rel16)
            ev += f"; largest relative difference {100 * big[0]:.1f} % ({big[1]})"
        if missing:
            ev += f" (incomplete: {len(missing)} inputs missing)"
        out.append(Claim(cid, "Appendix B" if cid == "C16" else "Sec. I, Sec. V", sentence, check, ev, ok))
    return out


def sonine_claims(cache=None):
    """C17, C18 (beyond the paper, issue 19; fig9): which first Sonine form the DSMC of driven IHS prefers
    (C17: the modified form of Appendix B has the smaller chi^2 for every condition and quantity), and
    whether that form describes it within the error bars (C18: p >= 0.01 over all points). The IMM DSMC at
    the same parameters against exact IMM, the estimator's control, is reported beside both."""
    from imm_ns.studies.sonine_verdict import FORMS, _total, fig9_chi2, p_value
    s17 = ("the DSMC of driven IHS prefers Appendix B's modified first Sonine forms of eta*, kappa*, mu* to the "
           "standard ones (beyond the paper)")
    s18 = "Appendix B's modified first Sonine forms describe the DSMC of driven IHS within its error bars (beyond the paper)"
    check = ("fig9: chi^2 of the IHS DSMC points of kappa*, mu*, eta* (threshold and xi*_s = 1, d = 2, 3) against "
             "each form, p-value for as many degrees of freedom as points; the IMM DSMC at the same parameters "
             "against exact IMM is the estimator's control")
    try:
        table, scene = fig9_chi2(cache)
    except MissingResultError as exc:
        return [Claim(cid, "Appendix B (beyond the paper)", s, check, f"not checked: {exc}", None)
                for cid, s in (("C17", s17), ("C18", s18))]
    per = "; ".join(f"{c.name} {q}: {table[(c.name, q, 'modified')][0]:.1f} (M) / {table[(c.name, q, 'standard')][0]:.1f} "
                    f"(S) / {table[(c.name, q, 'imm')][0]:.1f} (IMM control, {table[(c.name, q, 'imm')][1]} points) for "
                    f"{table[(c.name, q, 'modified')][1]} points" for c in scene.conditions for q in scene.quantities)
    totals = "; ".join(f"{form}: chi^2 = {chi:.1f} for {n} points, p = {p_value(chi, n):.2g}"
                       for form in FORMS for chi, n in [_total(table, form)])
    prefers = all(table[(c.name, q, "modified")][0] <= table[(c.name, q, "standard")][0]
                  for c in scene.conditions for q in scene.quantities)
    chi_m, n_m = _total(table, "modified")
    return [Claim("C17", "Appendix B (beyond the paper)", s17, check, f"{totals}; per condition: {per}", prefers),
            Claim("C18", "Appendix B (beyond the paper)", s18, check, f"{totals}", p_value(chi_m, n_m) >= 0.01)]


def ledger():
    return [threshold_values(), a2_magnitudes(), delta_difference(), ihs_lines_overlap(), viscosity_trend(),
            *conductivity_shape(), mu_small(), differences_grow(), elastic_limit(), free_cooling_limit(),
            stochastic_limit(), *dsmc_agreement(), *transport_dsmc(), *sonine_claims()]


def render(claims, fmt="text"):
    if fmt == "markdown":
        lines = ["# Claims ledger", "",
                 "Generated by `imm-ns claims --format markdown > docs/claims.md`; do not edit by hand. Each of the "
                 "paper's qualitative statements about its results, checked under the implemented (derived) "
                 "formulas at the parameters of the figure it refers to. A claim that does not hold is a finding "
                 "about the paper's own formulas, reported as such.", "",
                 _count(claims) + ".", ""]
        for c in claims:
            lines += [f"## {c.id} — {c.verdict}", "",
                      f"*{c.where}:* {c.sentence}.", "", f"- check: {c.check}", f"- evidence: {c.evidence}", ""]
        return "\n".join(lines)
    out = []
    for c in claims:
        out += [f"{c.id} [{c.verdict}] ({c.where}) {c.sentence}",
                f"    check:    {c.check}", f"    evidence: {c.evidence}"]
    out.append(_count(claims))
    return "\n".join(out) + "\n"


def _count(claims):
    """'8 of 14 claims hold' (+ how many could not be checked: those are not counted as failing)."""
    checked = [c for c in claims if c.holds is not None]
    text = f"{sum(c.holds for c in checked)} of {len(checked)} claims hold"
    missing = len(claims) - len(checked)
    return text + (f" ({missing} could not be checked: their evidence is missing)" if missing else "")
