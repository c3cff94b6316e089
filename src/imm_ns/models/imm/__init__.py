"""Inelastic Maxwell models (IMM): Secs. 2-5 of Chamorro, Garzó & Vega Reyes, one function per equation
(the label of the LaTeX source in each docstring). :mod:`.steady`: collisional moments, the homogeneous
steady state and the derivatives of a2 (Secs. 2-4); :mod:`.transport`: the Navier-Stokes coefficients
(Sec. 5). Everything is available here: ``from imm_ns.models import imm; imm.thermal_conductivity(...)``."""
from imm_ns.models.imm.steady import *  # noqa: F401,F403
from imm_ns.models.imm.steady import (_dd_rates, _den_4_17_dd, _den_5_12_dd, _den_5_13_dd,  # noqa: F401
                                      _den_5_15_dd, _exact, _f)
from imm_ns.models.imm.transport import *  # noqa: F401,F403
from imm_ns.models.imm import steady as _steady, transport as _transport

__all__ = list(_steady.__all__) + list(_transport.__all__)
