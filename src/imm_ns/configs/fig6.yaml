# Fig. 6 of Chamorro, Garzó & Vega Reyes: reduced coefficient e D vs alpha, beta = 1/2, xi*_s = 1, q = 1/2.
# IMM: Eqs. (5.14)-(5.19) (solid); IHS: Appendix B, Eqs. (b1)-(b12) (dashed).
figure: fig6
description: "eD vs alpha, beta = 1/2, xi*_s = 1, q = 1/2, d = 2 and 3: IMM solid, IHS dashed"
params: {q: 0.5, beta: 0.5, xi: 1.0}
alpha: {start: 0.0, stop: 1.0, num: 201}
panels:
  - {d: 2, label: "(a) $d=2$"}
  - {d: 3, label: "(b) $d=3$"}
series:
  - {model: imm, quantity: eD, label: "IMM, Eq. (5.17)", style: {color: k, linestyle: "-"}}
  - {model: ihs, quantity: eD, label: "IHS, Eq. (b11)", style: {color: k, linestyle: "--"}}
axes: {xlabel: "$\\alpha$", ylabel: "$e^*_D$"}
# DSMC symbols (beyond the paper; circles IMM, squares IHS): e_D* from the runs of Figs. 4-5 (the <v^4>
# relaxation of the divergence source D, docs/dsmc_heatflux.md); shipped, else run and cached.
simulated:
  - {model: imm, quantity: eD, alpha: [0.2, 0.4, 0.6, 0.8], particles: 100000, seed: 21, label: "DSMC, IMM"}
  - {model: ihs, quantity: eD, alpha: [0.2, 0.4, 0.6, 0.8], particles: 100000, seed: 22, label: "DSMC, IHS"}
