# Fig. 9 (beyond the paper, issue 19): which first Sonine approximation describes driven inelastic hard
# spheres? Appendix B's eta*, kappa*, mu* are the *modified* first Sonine forms (trial functions weighted by
# f^(0), Garzo, Santos & Montanero 2007); the standard forms (Maxwellian-weighted) differ in the a2
# coefficients of nu*_eta, nu*_kappa only (imm-ns docs sonine). Each panel: relative to the modified form
# (zero line), the standard form (dashed) and the IHS DSMC points (filled, 1 sigma); small open symbols:
# IMM DSMC at the same parameters relative to the exact IMM results, the estimator's control.
# At the threshold (beta = 0: white noise only, xi*_s = zeta*_s) the forms differ most: 32 heat-flux
# replicas of N = 10^5 and shear runs of N = 10^4 per point. At xi*_s = 1 the points are those of
# Figs. 3-6 (same seeds: shipped, nothing rerun); the third column repeats xi*_s = 1 at d = 2 with 400
# replicas per point (sigma(kappa*) below 0.8 %, the issue's target), where the two forms differ by 2-3.5 %.
# The IHS kappa*, mu* points use the heat-flux estimator with its two Sonine inputs (slopes of ln zeta*)
# replaced by their DSMC measurements (kinds zeta_slope, zeta_slope_steady: DSMC points of this figure too).
figure: fig9
kind: sonine
description: "IHS Navier-Stokes coefficients by DSMC against the modified (App. B) and standard first Sonine forms, d = 2, 3"
alpha: {start: 0.0, stop: 1.0, num: 101}
conditions:
  - {name: threshold, label: "$\\beta=0$, $\\xi^*_\\mathrm{s}=\\zeta^*_\\mathrm{s}$ (threshold)", beta: 0, xi: threshold,
     alpha: [0.2, 0.3, 0.4, 0.5, 0.6, 0.8], heat_seeds: [92, 91], eta_seeds: [94, 93]}
  - {name: xi1, label: "$\\beta=1/2$, $\\xi^*_\\mathrm{s}=1$ (Figs. 3-6)", beta: 0.5, xi: 1.0,
     alpha: [0.2, 0.4, 0.6, 0.8], heat_seeds: [22, 21], eta_seeds: [12, 11]}
  - {name: xi1p, label: "$\\xi^*_\\mathrm{s}=1$, $d=2$, 400 replicas", beta: 0.5, xi: 1.0, alpha: [0.2, 0.3, 0.4],
     replicas: 400, dimensions: [2], simulate: [kappa_ratio, mu], heat_seeds: [96, 95], eta_seeds: [98, 97]}
quantities: [kappa_ratio, mu, eta_ratio]
dimensions: [2, 3]
simulated: {validate_imm: true}
