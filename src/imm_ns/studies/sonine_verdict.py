"""Which first Sonine form describes driven IHS (issue 19, fig9): chi^2 and p-value of the IHS DSMC
points of fig9 against each form, and of the IMM points at the same parameters against exact IMM
(the estimator's control), per bath condition and quantity and over all points."""
from __future__ import annotations


FORMS = ("modified", "standard", "imm")


def fig9_chi2(cache=None):
    """{(condition, quantity, form): (chi^2, n)} from fig9's columns (DSMC from the store only)."""
    from imm_ns.figures.kinds import evaluate, load_builtin
    from imm_ns.figures.sonine import chi2_of_forms
    scene = load_builtin("fig9")
    cols, _ = evaluate(scene, sim="cache", cache=cache)
    return chi2_of_forms(cols, scene), scene


def _total(table, form, condition=None):
    chi = sum(v[0] for k, v in table.items() if k[2] == form and condition in (None, k[0]))
    n = sum(v[1] for k, v in table.items() if k[2] == form and condition in (None, k[0]))
    return chi, n


def p_value(chi, n):
    from scipy.stats import chi2
    return float(chi2.sf(chi, n)) if n else float("nan")


def verdict_markdown(cache=None):
    """The per-point table and the chi^2 summary of docs/sonine.md, from fig9's columns
    (``python -m imm_ns.studies.sonine_verdict``)."""
    import numpy as np

    from imm_ns.figures.kinds import evaluate, load_builtin
    from imm_ns.figures.sonine import chi2_of_forms
    scene = load_builtin("fig9")
    cols, _ = evaluate(scene, sim="cache", cache=cache)
    lines = ["| condition | quantity | d | α | DSMC (IHS) | modified (M) | z_M | standard (S) | z_S | IMM DSMC / exact − 1 |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for c in scene.conditions:
        for q in scene.quantities:
            for d in scene.dims_of(c):
                if f"{c.name}_{q}_dsmc_ihs_d{d}" not in cols:          # not simulated at this condition
                    continue
                y, e = cols[f"{c.name}_{q}_dsmc_ihs_d{d}"], cols[f"{c.name}_{q}_dsmc_ihs_d{d}_err"]
                m, s = cols[f"{c.name}_{q}_ihs_d{d}"], cols[f"{c.name}_{q}_ihs_standard_d{d}"]
                ri, re = cols.get(f"{c.name}_{q}_dsmc_imm_rel_d{d}"), cols.get(f"{c.name}_{q}_dsmc_imm_rel_d{d}_err")
                for i in np.flatnonzero(np.isfinite(y)):
                    imm_txt = (f"{100 * ri[i]:+.1f} ± {100 * re[i]:.1f} %" if ri is not None and np.isfinite(ri[i])
                               else "refused (outside the method's domain)")
                    lines.append(f"| {c.name} | {q} | {d} | {scene.alpha[i]:.1f} | {y[i]:.4f} ± {e[i]:.4f} | "
                                 f"{m[i]:.4f} | {(y[i] - m[i]) / e[i]:+.1f} | {s[i]:.4f} | {(y[i] - s[i]) / e[i]:+.1f} | "
                                 f"{imm_txt} |")
    table = chi2_of_forms(cols, scene)
    lines += ["", "| condition | quantity | χ² (M) | χ² (S) | χ² IMM control | points |", "|---|---|---|---|---|---|"]
    for c in scene.conditions:
        for q in scene.quantities:
            (cm, n), (cs, _), (ci, ni) = (table[(c.name, q, f)] for f in FORMS)
            if not n:
                continue
            lines.append(f"| {c.name} | {q} | {cm:.1f} | {cs:.1f} | {ci:.1f} ({ni}) | {n} |")
    for form in FORMS:
        chi, n = _total(table, form)
        lines.append(f"\nall points, {form}: χ² = {chi:.1f} for {n} points, p = {p_value(chi, n):.2g}")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(verdict_markdown(), end="")
