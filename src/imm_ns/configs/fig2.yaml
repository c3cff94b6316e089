# Fig. 2: Delta = (d a2/d xi*)_s vs alpha for the stochastic thermostat (beta = 0, xi*_s = zeta*_s).
# IMM: Eq. (4.17) with q = 1/2 (solid). IHS: Eq. (b8), quadratic term dropped (dotted, the GCV13 line),
# and the same first-Sonine equation with the quadratic term kept (dashed; stands in for the GMT12 line,
# see docs/ihs_delta_quadratic.md).
figure: fig2
description: "Delta vs alpha, stochastic thermostat, d = 2 and 3: IMM (4.17), IHS (b8) and IHS quadratic"
params: {q: 0.5, beta: 0.0, xi: threshold}
alpha: {start: 0.0, stop: 1.0, num: 201}
# The two IHS lines differ by at most 0.013 (1-2 % of the plotted range): each panel's inset shows their
# difference, (Delta^2 kept) - (b8), so that the legend's third line can be told apart.
panels:
  - {d: 2, label: "(a) $d=2$", label_at: [0.05, 0.88],
     inset: {difference: [2, 1], bounds: [0.55, 0.07, 0.42, 0.22], label: "IHS: $\\Delta^2$ kept $-$ (b8)"}}
  - {d: 3, label: "(b) $d=3$", label_at: [0.05, 0.88],
     inset: {difference: [2, 1], bounds: [0.55, 0.07, 0.42, 0.22], label: "IHS: $\\Delta^2$ kept $-$ (b8)"}}
series:
  - {model: imm, quantity: Delta, label: "IMM, Eq. (4.17)", style: {color: k, linestyle: "-"}}
  - {model: ihs, quantity: Delta, label: "IHS, Eq. (b8)", style: {color: k, linestyle: ":", linewidth: 2.0}}
  - {model: ihs, quantity: Delta_quadratic, label: "IHS, $\\Delta^2$ term kept", style: {color: k, linestyle: "--", linewidth: 1.0}}
# The legend sits above the panels (outside upper center): inside, the IMM curve ran through its entries.
axes: {xlabel: "$\\alpha$", ylabel: "$\\Delta$", legend: "outside upper center"}
figsize: [6.8, 3.2]
