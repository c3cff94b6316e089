# Fig. 1 of Chamorro, Garzó & Vega Reyes: steady fourth cumulant a2,s vs alpha, d = 3, xi*_s = 0.62.
# IMM: Eq. (3.13) (exact); IHS: Eq. (b7) (first Sonine). a2,s does not depend on beta (any beta > 0).
figure: fig1
description: "a2,s vs alpha, d = 3, xi*_s = <xi>: IMM (3.13) solid, IHS (b7) dashed"
params: {q: 0.5, beta: 0.5, xi: 0.62}
alpha: {start: 0.0, stop: 1.0, num: 201}
panels:
  - {d: 3, label: "$d=<d>$, $\\xi^*_\\mathrm{s}=<xi>$"}
series:
  - {model: imm, quantity: a2, label: "IMM, Eq. (3.13)", style: {color: k, linestyle: "-"}}
  - {model: ihs, quantity: a2, label: "IHS, Eq. (b7)", style: {color: k, linestyle: "--"}}
# DSMC symbols (circles IMM, squares IHS): run by `imm-ns plot fig1` when not in the cache
# (shipped with imm-ns in imm_ns/data/dsmc), stopped when the standard error of a2 reaches `accuracy`.
simulated:
  - {model: imm, alpha: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9], accuracy: 2.0e-4, particles: 100000, seed: 1,
     label: "DSMC, IMM"}
  - {model: ihs, alpha: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9], accuracy: 2.0e-4, particles: 100000, seed: 2,
     label: "DSMC, IHS"}
axes: {xlabel: "$\\alpha$", ylabel: "$a_{2,\\mathrm{s}}$"}
figsize: [3.6, 2.9]
