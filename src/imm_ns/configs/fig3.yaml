# Fig. 3 of Chamorro, Garzó & Vega Reyes: reduced shear viscosity vs alpha, beta = 1/2, xi*_s = 1, q = 1/2.
# IMM: Eqs. (5.14)-(5.19) (solid); IHS: Appendix B, Eqs. (b1)-(b12) (dashed).
figure: fig3
description: "eta_ratio vs alpha, beta = <beta>, xi*_s = <xi>, q = <q>, d = 2 and 3: IMM solid, IHS dashed"
params: {q: 0.5, beta: 0.5, xi: 1.0}
alpha: {start: 0.0, stop: 1.0, num: 201}
panels:
  - {d: 2, label: "(a) $d=2$"}
  - {d: 3, label: "(b) $d=3$"}
series:
  - {model: imm, quantity: eta_ratio, label: "IMM, Eq. (5.14)", style: {color: k, linestyle: "-"}}
  - {model: ihs, quantity: eta_ratio, label: "IHS, Eq. (b1)", style: {color: k, linestyle: "--"}}
axes: {xlabel: "$\\alpha$", ylabel: "$\\eta^*_\\mathrm{s}/\\eta^*_{\\mathrm{s},0}$"}
# DSMC symbols (beyond the paper; circles IMM, squares IHS): eta*_s by uniform shear flow at a* = 0.1, 0.15,
# 0.2, extrapolated to a* -> 0 (docs/dsmc_transport.md), N = 10^4; shipped with imm-ns, else run and cached.
# The IMM and IHS symbols at one alpha are drawn 0.04 apart in alpha (alpha_offset: drawing only, the CSV
# keeps the true alpha), so that neither hides the other.
simulated:
  - {model: imm, quantity: eta_ratio, alpha: [0.2, 0.4, 0.6, 0.8], particles: 10000, seed: 11, alpha_offset: -0.02,
     label: "DSMC, IMM"}
  - {model: ihs, quantity: eta_ratio, alpha: [0.2, 0.4, 0.6, 0.8], particles: 10000, seed: 12, alpha_offset: 0.02,
     label: "DSMC, IHS"}
