"""Unsteady IMM states at fixed theta (Eq. 4.12): the normal solution in xi* of (4.16), (5.4)-(5.10)
(:mod:`.solver`, on the panels of :mod:`.grid`; local analysis at xi*_s and accuracy: :mod:`.local`), the equations themselves (:mod:`.equations`), the exact moment equations in time
(:mod:`.moments`) and an independent mpmath reference (:mod:`.reference`).

``from imm_ns import unsteady; unsteady.normal_solution(xi, d, q, alpha, theta)``.
"""
from imm_ns.unsteady.solver import NAMES, normal_solution, steady_point, validity  # noqa: F401
from imm_ns.unsteady.local import exponents, local_exponents, one_sided_slopes  # noqa: F401
