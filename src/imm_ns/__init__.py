"""imm-ns: Navier-Stokes transport coefficients of driven inelastic Maxwell models
(IMM) and inelastic hard spheres (IHS), after Chamorro, Garzó & Vega Reyes.

``from imm_ns import imm, ihs`` gives one function per equation of the paper;
:func:`imm_ns.models.transport.coefficients` gives every steady-state quantity of a
model at once.
"""
__version__ = "0.1.0"

from imm_ns.models import ihs, imm  # noqa: E402,F401
from imm_ns.models.transport import coefficients  # noqa: E402,F401
from imm_ns import unsteady  # noqa: E402,F401
