"""The measurement plug-ins of the run driver, one per kind (each defines its state, step, stopping test,
checkpoint arrays and result; :mod:`imm_ns.dsmc.driver` does the rest):

=================  ===============================================  =======================================================
kind               measures                                         module
=================  ===============================================  =======================================================
a2                 a2, T of the steady state (Fig. 1)               :mod:`.a2`
eta                eta*_s by uniform shear flow, a* -> 0 (Fig. 3)   :mod:`.shear` (closed forms: :mod:`.usf`)
heat               kappa*_s, mu*_s, e_D* by relaxation (Figs. 4-6)  :mod:`.heat` (:mod:`.heat_states`, :mod:`.heat_theory`)
transient          T(t), a2(t) from T(0) != T_s (Fig. 7)            :mod:`.transient`
zeta_slope         d ln zeta*/d ln xi* of IHS (lam, c_B: issue 19)  :mod:`.zeta_slope`
zeta_slope_steady  d ln zeta*/d ln xi*_s, IHS steady states (c_B)   :mod:`.zeta_slope`
=================  ===============================================  =======================================================
"""
from imm_ns.dsmc.measurements.a2 import A2
from imm_ns.dsmc.measurements.heat import Heat
from imm_ns.dsmc.measurements.shear import Eta
from imm_ns.dsmc.measurements.transient import Transient
from imm_ns.dsmc.measurements.zeta_slope import SteadySlope, ZetaSlope

KINDS = {m.kind: m for m in (A2, Eta, Heat, Transient, ZetaSlope, SteadySlope)}

# the quantities `imm-ns simulate --quantity` measures, and the kind that measures each
SIMULATE = {"a2": "a2", "eta": "eta", "kappa": "heat", "mu": "heat", "eD": "heat"}


def for_quantity(quantity, params, rule=None):
    """The measurement of ``quantity`` (a key of :data:`SIMULATE`) at the point ``params``."""
    return KINDS[SIMULATE[quantity]](params, rule)
