# Fig. 4 of Chamorro, Garzó & Vega Reyes: reduced thermal conductivity vs alpha, beta = 1/2, xi*_s = 1, q = 1/2.
# IMM: Eqs. (5.14)-(5.19) (solid); IHS: Appendix B, Eqs. (b1)-(b12) (dashed).
figure: fig4
description: "kappa_ratio vs alpha, beta = <beta>, xi*_s = <xi>, q = <q>, d = 2 and 3: IMM solid, IHS dashed"
params: {q: 0.5, beta: 0.5, xi: 1.0}
alpha: {start: 0.0, stop: 1.0, num: 201}
panels:
  - {d: 2, label: "(a) $d=2$"}
  - {d: 3, label: "(b) $d=3$"}
series:
  - {model: imm, quantity: kappa_ratio, label: "IMM, Eq. (5.15)", style: {color: k, linestyle: "-"}}
  - {model: ihs, quantity: kappa_ratio, label: "IHS, Eq. (b2)", style: {color: k, linestyle: "--"}}
axes: {xlabel: "$\\alpha$", ylabel: "$\\kappa^*_\\mathrm{s}/\\kappa^*_{\\mathrm{s},0}$"}
# DSMC symbols (beyond the paper; circles IMM, squares IHS): kappa*_s and mu*_s from one run per point, the
# relaxation of a prepared Chapman-Enskog state (docs/dsmc_heatflux.md), 32 replicas of N = 10^5; shipped
# with imm-ns, else run and cached (Figs. 4 and 5 share the runs).
simulated:
  - {model: imm, quantity: kappa_ratio, alpha: [0.2, 0.4, 0.6, 0.8], particles: 100000, seed: 21, label: "DSMC, IMM"}
  - {model: ihs, quantity: kappa_ratio, alpha: [0.2, 0.4, 0.6, 0.8], particles: 100000, seed: 22, label: "DSMC, IHS"}
