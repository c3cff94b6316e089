# Fig. 6 of Chamorro, Garzó & Vega Reyes: reduced coefficient e D vs alpha, beta = 1/2, xi*_s = 1, q = 1/2.
# IMM: Eqs. (5.14)-(5.19) (solid); IHS: Appendix B, Eqs. (b1)-(b12) (dashed).
figure: fig6
# Panel (b), IHS, alpha = 0.8: -0.011 +- 0.008 (the shipped heat-flux result). e_D* is near zero there: the mean
# <v^4>_D of the 32 replicas falls from -0.058 at s = 0 to the level of its noise (a few 1e-3) by s ~ 1/nu, and
# the exponential tail fitted to it on [0.5, 2.5]/nu (docs/dsmc_heatflux.md, sections 3 and 5) comes out nearly
# flat, rate 0.009 nu against 2.0 and 2.2 nu at alpha = 0.2, 0.4. Integrated to infinite time, that tail is
# -0.0104 of the -0.0110; the measured curve itself integrates to -0.0009 over [0, 2.5/nu] and (b11) gives
# -0.0008. The jackknife refits the tail without each replica in turn, so the error is that of the extrapolation.
description: "eD vs alpha, beta = 1/2, xi*_s = 1, q = 1/2, d = 2 and 3: IMM solid, IHS dashed. The IHS DSMC point
  at d = 3, alpha = 0.8 (-0.011 +- 0.008) lies below panel (b) and is drawn at its edge with its value: e_D* is
  near zero there, and the tail fitted to <v^4>_D comes out nearly flat (rate 0.009 nu, against 2 nu at alpha =
  0.2, 0.4), so its extrapolation to infinite time makes most of the value and of the error"
params: {q: 0.5, beta: 0.5, xi: 1.0}
alpha: {start: 0.0, stop: 1.0, num: 201}
panels:
  - {d: 2, label: "(a) $d=2$"}
# Panel (b)'s range stops at -0.008: the IHS alpha = 0.8 point (-0.011 +- 0.008, see the description) stretched
# it by 40 % (to -0.021); it is drawn on the lower edge, an arrow pointing down, its value beside it.
  - {d: 3, label: "(b) $d=3$", ylim: [-0.008, 0.0225],
     note: "IHS, $\\alpha=0.8$ off scale: large error\nas $e^*_D\\approx 0$ and the tail fitted to\n$\\langle v^4\\rangle_D$ comes out nearly flat",
     note_at: [0.30, 0.775]}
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
