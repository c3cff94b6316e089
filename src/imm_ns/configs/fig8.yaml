# Fig. 8 (beyond the paper): the unsteady Navier-Stokes coefficients eta*, kappa*, mu*, e_D* of IMM, normal
# solutions of (5.4)-(5.6), (5.10) at theta = 0.5, q = 1/2, alpha = 1/2, against xi*/xi*_s; d = 2 and 3;
# circles (d = 3: filled dots, so that the two show where they coincide, panels (b), (c)): the steady values
# (5.14)-(5.17) at xi* = xi*_s. kappa* and mu* reach them with infinite slope. Panels whose values span more
# than three decades (kappa*, mu*, e_D*) are drawn on a log axis: mu* and e_D* fall by 4-5 decades above xi*_s.
# alpha, q and theta: the line above the panels.
figure: fig8
kind: unsteady
description: "unsteady eta*, kappa*, mu*, e_D* vs xi*/xi*_s at theta = 0.5 (q = 1/2, alpha = 1/2), d = 2 and 3"
params: {q: 0.5, alpha: 0.5}
xi_ratio: {start: 0.05, stop: 20, num: 241}
panels:
  - {quantity: eta, label: "(a)", label_at: [0.05, 0.06]}
  - {quantity: kappa, label: "(b)", label_at: [0.05, 0.06]}
  - {quantity: mu, label: "(c)", label_at: [0.05, 0.06]}
  - {quantity: eD, label: "(d)", label_at: [0.05, 0.06]}
series:
  - {d: 2, theta: 0.5, label: "$d=2$", style: {color: k, linestyle: "--"}}
  - {d: 3, theta: 0.5, label: "$d=3$", style: {color: k, linestyle: "-"}}
axes: {xlabel: "$\\xi^*/\\xi^*_\\mathrm{s}$"}
figsize: [6.8, 5.6]
