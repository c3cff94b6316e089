"""Formula variants: the paper's printed forms that the errata correct, selectable by name.

A variant is a set of errata ids whose *printed* form is used; every other
formula uses the form derived from the paper's definitions. Names:

``derived``   no printed form (the default),
``printed``   every printed form,
``E1,E3``     a comma list of errata ids (see ``docs/errata.md``).
"""
from __future__ import annotations

from imm_ns.errors import InputError

ERRATA = {
    "E1": ("imm", "Eq. (3.13), closed form of a2,s: numerator 6(1-a)^2 and xi-term / (1+a)^2"),
    "E2": ("imm", "Eq. (5.18), theta_s: exponent of xi*_s is -q/(1+q), not +q/(1+q)"),
    "E3": ("ihs", "Eqs. (b8)-(b10): theta normalized as GCV13 in (b8)-(b9), as this paper in (b10), and xi^{+1/3} in (b10)"),
    "E4": ("ihs", "Eq. (b12), nu_gamma*: prefactor 1/(32 d (d+2)), printed 2/(96 (d+2)) is 2d/3 times larger"),
}


def parse_variant(text, where="variant"):
    """Return the frozenset of errata ids whose printed form ``text`` selects."""
    if text is None:
        return frozenset()
    if not isinstance(text, str):
        raise InputError(f"{where}: expected a string, got {text!r}; allowed: derived, printed, or a comma list of {', '.join(ERRATA)}")
    name = text.strip()
    if name == "derived":
        return frozenset()
    if name == "printed":
        return frozenset(ERRATA)
    ids = [p.strip().upper() for p in name.split(",")]
    bad = [p for p in ids if p not in ERRATA] + [p for p in set(ids) if ids.count(p) > 1]
    if bad or not ids:
        raise InputError(f"{where}: unknown variant {text!r}; allowed: derived, printed, or a comma list of {', '.join(ERRATA)}")
    return frozenset(ids)


def variant_name(ids):
    """Canonical name of a set of errata ids (inverse of :func:`parse_variant`)."""
    ids = frozenset(ids)
    if not ids:
        return "derived"
    if ids == frozenset(ERRATA):
        return "printed"
    return ",".join(sorted(ids))
