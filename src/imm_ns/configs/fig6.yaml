# Fig. 6 of Chamorro, Garzó & Vega Reyes: reduced coefficient e D vs alpha, beta = 1/2, xi*_s = 1, q = 1/2.
# IMM: Eqs. (5.14)-(5.19) (solid); IHS: Appendix B, Eqs. (b1)-(b12) (dashed).
figure: fig6
# Where e_D* is near zero (IHS, alpha >= 0.6) the measured <v^4>_D relaxation is at the level of its noise and the
# exponential tail fitted to it (docs/dsmc_heatflux.md) is poorly determined: those points have the largest
# error bars of the figure. A point outside a panel's ylim would be drawn on its edge with its value.
description: "eD vs alpha, beta = <beta>, xi*_s = <xi>, q = <q>, d = 2 and 3: IMM solid, IHS dashed; where e_D* is
  near zero the DSMC tail fit is poorly determined and the error bars are largest"
params: {q: 0.5, beta: 0.5, xi: 1.0}
alpha: {start: 0.0, stop: 1.0, num: 201}
panels:
  - {d: 2, label: "(a) $d=2$"}
  - {d: 3, label: "(b) $d=3$"}
series:
  - {model: imm, quantity: eD, label: "IMM, Eq. (5.17)", style: {color: k, linestyle: "-"}}
  - {model: ihs, quantity: eD, label: "IHS, Eq. (b11)", style: {color: k, linestyle: "--"}}
# The legend sits above the panels: in panel (a), its background hid the IMM point at alpha = 0.4.
axes: {xlabel: "$\\alpha$", ylabel: "$e^*_D$", legend: "outside upper center"}
figsize: [7.0, 3.2]
# DSMC symbols (beyond the paper; circles IMM, squares IHS): e_D* from the runs of Figs. 4-5 (the <v^4>
# relaxation of the divergence source D, docs/dsmc_heatflux.md); shipped, else run and cached.
# The IMM and IHS symbols at one alpha are drawn 0.04 apart in alpha (alpha_offset: drawing only, the CSV
# keeps the true alpha), so that neither hides the other.
simulated:
  - {model: imm, quantity: eD, alpha: [0.2, 0.4, 0.6, 0.8], particles: 100000, seed: 21, alpha_offset: -0.02,
     label: "DSMC, IMM"}
  - {model: ihs, quantity: eD, alpha: [0.2, 0.4, 0.6, 0.8], particles: 100000, seed: 22, alpha_offset: 0.02,
     label: "DSMC, IHS"}
