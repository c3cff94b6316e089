"""Unsteady IMM states at fixed theta (Eq. 4.12): the normal solution in xi* of (4.16), (5.4)-(5.10)
(:mod:`.solver`), the equations themselves (:mod:`.equations`), the exact moment equations in time
(:mod:`.moments`) and an independent mpmath reference (:mod:`.reference`).

``from imm_ns import unsteady; unsteady.normal_solution(xi, d, q, alpha, theta)``.
"""
from imm_ns.unsteady.solver import (NAMES, exponents, local_exponents, normal_solution, one_sided_slopes,  # noqa: F401
                                    steady_point, validity)
