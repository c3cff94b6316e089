"""Formula variants: the paper's printed forms that the errata correct, and the other first Sonine
approximation of the IHS coefficients, selectable by name.

A variant is a set of ids: errata ids whose *printed* form is used (every other formula uses the form
derived from the paper's definitions), and ``standard``, the standard first Sonine approximation of
IHS (Maxwellian-weighted trial functions) instead of the *modified* one that Appendix B prints
(trial functions weighted by the homogeneous distribution; docs/sonine.md). Names:

``derived``        no printed form, Appendix B's (modified) Sonine form (the default),
``printed``        every printed form,
``E1,E3``          a comma list of ids (errata, see ``docs/errata.md``; ``standard``),
``standard``       the standard first Sonine eta*, kappa*, mu* of IHS (with the derived formulas).
"""
from __future__ import annotations

from imm_ns.errors import InputError

ERRATA = {
    "E1": ("imm", "Eq. (3.13), closed form of a2,s: numerator 6(1-a)^2 and xi-term / (1+a)^2"),
    "E2": ("imm", "Eq. (5.18), theta_s: exponent of xi*_s is -q/(1+q), not +q/(1+q)"),
    "E3": ("ihs", "Eqs. (b8)-(b10): theta normalized as GCV13 in (b8)-(b9), as this paper in (b10), and xi^{+1/3} in (b10)"),
    "E4": ("ihs", "Eq. (b12), nu_gamma*: prefactor 1/(32 d (d+2)), printed 2/(96 (d+2)) is 2d/3 times larger"),
}


FORMS = {
    "standard": ("ihs", "standard first Sonine approximation (Maxwellian-weighted trial functions): the a2 terms of "
                        "(b4), (b5) are -a2/32 and (4+5d-3(4-d)alpha) a2/512 instead of Appendix B's modified 7 a2/16 and "
                        "(296+217d-3(160+11d)alpha) a2/256 (imm-ns docs sonine; not an erratum: the paper uses the modified "
                        "form)"),
}
VARIANTS = {**ERRATA, **FORMS}
"""Every selectable id and the model it concerns."""


def parse_variant(text, where="variant"):
    """Return the frozenset of errata ids whose printed form ``text`` selects."""
    if text is None:
        return frozenset()
    if not isinstance(text, str):
        raise InputError(f"{where}: expected a string, got {text!r}; allowed: derived, printed, or a comma list of {', '.join(VARIANTS)}")
    name = text.strip()
    if name == "derived":
        return frozenset()
    if name == "printed":
        return frozenset(ERRATA)
    ids = [p.strip().upper() for p in name.split(",")]
    ids = [p if p in ERRATA else p.lower() for p in ids]
    bad = [p for p in ids if p not in VARIANTS] + [p for p in set(ids) if ids.count(p) > 1]
    if bad or not ids:
        raise InputError(f"{where}: unknown variant {text!r}; allowed: derived, printed, or a comma list of {', '.join(VARIANTS)}")
    return frozenset(ids)


def variant_name(ids):
    """Canonical name of a set of errata ids (inverse of :func:`parse_variant`)."""
    ids = frozenset(ids)
    if not ids:
        return "derived"
    if ids == frozenset(ERRATA):
        return "printed"
    return ",".join(sorted(ids, key=lambda e: (e not in ERRATA, e)))
