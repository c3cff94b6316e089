# Fig. 7 (beyond the paper): the unsteady normal solution a2(xi*) of (4.16) at three fixed theta (Eq. 4.12),
# d = 3, q = 1/2, alpha = 1/2, against xi*/xi*_s; circles (theta = 0.5: a filled dot): the steady a2,s of (3.13).
# Grey: trajectories of the exact moment equations (T, <V^4>) at theta = 0.5 from T(0)/T_s = 0.01, 0.05 (cold:
# they enter from the right) and 100, 1000 (hot: from the left), a2(0) = -0.1 and 0.3; squares: DSMC
# transients (20 replicas, N = 10^4) from Maxwellians at T(0)/T_s = 0.05 (heating, T crosses a decade), 20
# and 100 (cooling). Trajectories from ever hotter or colder states follow the line ever more closely.
# Drawing (render_unsteady): a DSMC symbol within two symbol widths of one already drawn, or of a steady
# marker, is left out (the panel says how many are drawn; fig7.csv has every point); the y-range is that of
# what lies inside the x-range; the line above the panel gives the parameters every series shares.
figure: fig7
kind: unsteady
description: "unsteady a2 vs xi*/xi*_s at theta = 0.25, 0.5, 1 (d = 3, q = 1/2): normal solution, moment equations, DSMC"
params: {q: 0.5, alpha: 0.5}
xi_ratio: {start: 0.05, stop: 20, num: 241}
panels:
  - {quantity: a2}       # d, q and alpha: the line above the panel (the parameters all series share)
series:
  - {d: 3, theta: 0.25, label: "$\\theta=0.25$", style: {color: C0, linestyle: "-"}}
  - {d: 3, theta: 0.5, label: "$\\theta=0.5$", style: {color: k, linestyle: "-"}}
  - {d: 3, theta: 1.0, label: "$\\theta=1$", style: {color: C3, linestyle: "-"}}
trajectories:
  - {d: 3, theta: 0.5, T0: [0.01, 0.05, 100, 1000], a2_0: [-0.1, 0.3], label: "moment equations, $\\theta=0.5$"}
simulated:
  - {d: 3, theta: 0.5, T0: [0.05, 20, 100], replicas: 20, particles: 10000, seed: 500, label: "DSMC, $\\theta=0.5$"}
axes: {xlabel: "$\\xi^*/\\xi^*_\\mathrm{s}$", ylabel: "$a_2$"}
figsize: [5.2, 3.9]
