"""Reference Navier-Stokes coefficients of a driven dilute IHS gas in two first-Sonine approximations.

Standalone (numpy only; no imports from imm_ns).  Derivation: docs/sonine.md.

System: inelastic hard spheres/disks (d dimensions, constant alpha), low density, driven by
the bath of Chamorro, Garzo & Vega Reyes (drag -gamma_b V plus white noise xi_b, Eqs. 3.1,
4.10-4.12), Chapman-Enskog to first order around the homogeneous driven state, evaluated at the
steady state (Lambda* = 0).  All frequencies are reduced with the paper's nu = (d+2) nu_0 / 2
(Eq. 2.12.2), so that the results are in the notation of the paper's Appendix B, (b1)-(b12).

The two approximations differ ONLY in the a2-coefficients of the two collision frequencies

    nu*_eta   = (3 - 3 alpha + 2d)(1+alpha) / (2d(d+2)) * (1 + c_eta a2)
    nu*_kappa = 2(1+alpha)/(d(d+2)) * [ (d-1)/2 + 3(d+8)(1-alpha)/16 + c_kappa a2 ]

    form        c_eta    c_kappa
    standard    -1/32    (4 + 5d - 3(4-d) alpha) / 512            (trial f_M x polynomial)
    modified    7/16     (296 + 217d - 3(160+11d) alpha) / 256     (trial f^(0) x polynomial)

(the modified heat-flux trial polynomial is c^2 - (d+2)(1+a2)/2, i.e. orthogonal to c under
f^(0), so that the trial function carries no momentum).  The transport coefficients themselves
have the same structure (b1)-(b3), (b11) in both forms, because every bath term and every source
term of the moment equations is an exact moment (see docs/sonine.md, Sec. 4):

    eta*   = 2/(d+2) / (nu*_eta + 2 gamma)                                             (b1)
    kappa* = 2(d-1)/(d(d+2)) (1 + 2 a2 - 3/2 xi Dxi)
             / (nu*_kappa + xi/2 [1 + 9(1-alpha^2) Dxi/(32 d)] - 2 zeta)              (b2)
    mu*    = { kappa* [zeta - 3(1-alpha^2)/(32 d) (theta Dth + xi Dxi)]
               + 2(d-1)/(d(d+2)) [a2 - theta Dth - xi Dxi] } / (nu*_kappa + 3 gamma)   (b3)
    eD*    = - [ (d+3)/(2d) xi Dxi + theta Dth / 2 ] / (nu*_gamma + 4 gamma)          (b11)
    nu*_gamma = (1+alpha)[73 + 56d - (105+24d) alpha + 30 alpha^2 (1-alpha)] / (32 d (d+2))
                (errata E4, derived; a2-independent; identical in both forms)

with Dth = Dtheta/(1+q) = (2/3) Dtheta  (q = 1/2), i.e. Delta_theta of errata E3 (derived).
"""
import numpy as np

Q = 0.5  # collision-frequency exponent of the paper, nu ~ T^q (IHS: q = 1/2)

FORMS = ("standard", "modified")


def _check_form(form):
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")


def zeta0(alpha, d):
    """Maxwellian cooling rate (1 - alpha^2)/(2d) in units of nu."""
    return (1.0 - alpha ** 2) / (2.0 * d)


def nu_eta(form, alpha, d, a2):
    """Shear-viscosity collision frequency nu*_eta (units of nu), first order in a2."""
    _check_form(form)
    c = -1.0 / 32.0 if form == "standard" else 7.0 / 16.0
    return (3.0 - 3.0 * alpha + 2.0 * d) * (1.0 + alpha) / (2.0 * d * (d + 2.0)) * (1.0 + c * a2)


def nu_kappa(form, alpha, d, a2):
    """Heat-flux collision frequency nu*_kappa (= nu*_mu) (units of nu), first order in a2."""
    _check_form(form)
    if form == "standard":
        c = (4.0 + 5.0 * d - 3.0 * (4.0 - d) * alpha) / 512.0
    else:
        c = (296.0 + 217.0 * d - 3.0 * (160.0 + 11.0 * d) * alpha) / 256.0
    return 2.0 * (1.0 + alpha) / (d * (d + 2.0)) * (
        (d - 1.0) / 2.0 + 3.0 * (d + 8.0) * (1.0 - alpha) / 16.0 + c * a2)


def nu_gamma(alpha, d):
    """Decay rate of the fourth moment of f^(1) (b12, errata E4 derived), units of nu.

    nu*_4|_{a2=0} - (3/8) zeta0 (the last term is the first-order cooling rate
    zeta^(1) = (3/16) zeta0 nu delta a2, delta a2 = 2 e_D).  Same in both forms to first
    order in a2 (e_D* is itself O(a2))."""
    return (1.0 + alpha) * (73.0 + 56.0 * d - (105.0 + 24.0 * d) * alpha
                            + 30.0 * alpha ** 2 * (1.0 - alpha)) / (32.0 * d * (d + 2.0))


def transport(form, alpha, d, xi, a2, zeta, gamma, theta, Dxi, Dtheta):
    """Steady-state reduced NS coefficients of the driven dilute IHS gas.

    Parameters (all steady-state values, paper's units: frequencies over nu = (d+2) nu_0/2)
    ----------
    form   : "standard" (trial functions f_M x Sonine polynomial; BDKS98 / GD99) or
             "modified" (trial functions f^(0) x polynomial; Garzo-Santos-Montanero 2007).
    alpha  : coefficient of normal restitution, 0 < alpha <= 1.
    d      : dimension (2 or 3; any d >= 2 is accepted).
    xi     : xi*_s = m xi_b^2 / (T_s nu_s), reduced noise strength (Eq. 3.8).
    a2     : a_{2,s}, fourth cumulant of the steady homogeneous state, <c^4> = d(d+2)(1+a2)/4,
             c = V/sqrt(2T/m)  (first Sonine: Eq. b7, or the self-consistent threshold value).
    zeta   : zeta*_s = zeta_s/nu_s = (1-alpha^2)/(2d) (1 + 3 a2/16)   (Eq. b6), evaluated
             at the same a2.
    gamma  : gamma*_s = gamma_b/(m nu_s) = (xi*_s - zeta*_s)/2   (Eq. 3.9.1).
    theta  : theta_s of Eq. (4.12) with q = 1/2 (this paper's normalisation, NOT GCV13's):
             theta = beta (m xi_b^2 / (A n T_b^{3/2}))^{2/3}; at the steady state
             theta_s = gamma*_s xi*_s^{-1/3}  (Eq. 4.11; errata E2/E3 derived (b10)).
    Dxi    : (d a2 / d xi*)_s at fixed theta, the steady slope Delta_xi (Eq. b8, E3 derived).
    Dtheta : (d a2 / d theta)_s at fixed xi*, in the theta of Eq. (4.12).  The paper's
             Delta_theta of (b3), (b11) is Dtheta/(1+q) = (2/3) Dtheta (E3 derived (b9));
             only the invariant product theta*Dtheta enters.

    Returns dict(eta=eta*_s, kappa=kappa*_s, mu=mu*_s, eD=e_D*) with
    eta = eta0 eta*, eta0 = (d+2) p/(2 nu); kappa = kappa0 kappa*, kappa0 = d(d+2)/(2(d-1)) eta0/m;
    mu = (kappa0 T/n) mu*; e_D = e_D* nu^{-1} div U  (Eqs. 5.3, 5.9).
    """
    _check_form(form)
    alpha = float(alpha); d = float(d)
    one_m_a2 = 1.0 - alpha ** 2
    Dth = Dtheta / (1.0 + Q)           # Delta_theta of (b3), (b11)
    th_D = theta * Dth
    ne = nu_eta(form, alpha, d, a2)
    nk = nu_kappa(form, alpha, d, a2)
    pre = 2.0 * (d - 1.0) / (d * (d + 2.0))
    eta = 2.0 / (d + 2.0) / (ne + 2.0 * gamma)
    kappa = pre * (1.0 + 2.0 * a2 - 1.5 * xi * Dxi) / (
        nk + 0.5 * xi * (1.0 + 9.0 * one_m_a2 * Dxi / (32.0 * d)) - 2.0 * zeta)
    mu = (kappa * (zeta - 3.0 * one_m_a2 / (32.0 * d) * (th_D + xi * Dxi))
          + pre * (a2 - th_D - xi * Dxi)) / (nk + 3.0 * gamma)
    eD = -((d + 3.0) / (2.0 * d) * xi * Dxi + 0.5 * th_D) / (nu_gamma(alpha, d) + 4.0 * gamma)
    return dict(eta=eta, kappa=kappa, mu=mu, eD=eD)


def transport_hcs(form, alpha, d, a2=None):
    """Freely cooling (homogeneous cooling state) limit of the same derivation.

    Not the steady formulas at xi = gamma = 0: in the HCS Lambda* = -zeta* and the
    d/dt^(0) terms survive.  Gives the BDKS98/GD99 (standard) and GSM07 (modified) forms,
    written with frequencies in units of nu (the reduced coefficients eta*, kappa*, mu* are
    unit-free; in nu_0 units all frequencies are (d+2)/2 times larger):
        eta*   = 2/(d+2) / (nu*_eta - zeta*/2)
        kappa* = 2(d-1)/(d(d+2)) (1+2a2) / (nu*_kappa - 2 zeta*)
        mu*    = [zeta* kappa* + 2(d-1)/(d(d+2)) a2] / (nu*_kappa - 3 zeta*/2)
    a2 defaults to the HCS value 16(1-a)(1-2a^2)/(9+24d-a(41-8d)+30(1-a)a^2)."""
    if a2 is None:
        a2 = kurtosis_b7(alpha, d, 0.0)
    z = zeta0(alpha, d) * (1.0 + 3.0 * a2 / 16.0)
    pre = 2.0 * (d - 1.0) / (d * (d + 2.0))
    ne = nu_eta(form, alpha, d, a2); nk = nu_kappa(form, alpha, d, a2)
    eta = 2.0 / (d + 2.0) / (ne - 0.5 * z)
    kappa = pre * (1.0 + 2.0 * a2) / (nk - 2.0 * z)
    mu = (z * kappa + pre * a2) / (nk - 1.5 * z)
    return dict(eta=eta, kappa=kappa, mu=mu, a2=a2, zeta=z)


# ---------------------------------------------------------------------------------------
# Steady-state inputs (paper's (b6)-(b10) with the derived E3 forms) -- for the self-test.
# These reproduce imm_ns.models.ihs (checked in docs/sonine.md) but are independent code.
# ---------------------------------------------------------------------------------------
def kurtosis_b7(alpha, d, xi):
    """(b7): a2,s of IHS in the first Sonine approximation (xi = 0: van Noije-Ernst HCS)."""
    return 16.0 * (1 - alpha) * (1 - 2 * alpha ** 2) / (
        9 + 24 * d - alpha * (41 - 8 * d) + 30 * (1 - alpha) * alpha ** 2
        + 64 * d * (d + 2) * xi / (1 + alpha))


def kurtosis_threshold_b7(alpha, d):
    """a2 at xi = zeta*(a2) (stochastic thermostat): (b7) with (b6), a quadratic in a2."""
    A = 6.0 * (d + 2) * (1 - alpha)
    D = 73 + 56 * d - alpha * (105 + 24 * d) + 30 * (1 - alpha) * alpha ** 2
    N = 16.0 * (1 - alpha) * (1 - 2 * alpha ** 2)
    return 2 * N / (D + np.sqrt(D * D + 4 * A * N))


def _bracket(alpha, d):
    return (3.0 / 32.0) * (10 * d + 39 + 10 * alpha ** 2) + (d - 1) / (1 - alpha)


def steady_inputs(alpha, d, xi=None, threshold=False):
    """Return dict(xi, a2, zeta, gamma, theta, Dxi, Dtheta) at xi*_s = xi, or at the threshold."""
    if threshold:
        a2 = kurtosis_threshold_b7(alpha, d)
        zeta = zeta0(alpha, d) * (1 + 3 * a2 / 16)
        xi = zeta
    else:
        a2 = kurtosis_b7(alpha, d, xi)
        zeta = zeta0(alpha, d) * (1 + 3 * a2 / 16)
    gamma = 0.0 if threshold else 0.5 * (xi - zeta)
    theta = gamma * xi ** (-1.0 / 3.0)
    om = 1 - alpha ** 2
    Dxi = a2 / (19 * om / (32 * d) - (xi + 2 * gamma) / 4 - om / (2 * d * (d + 2)) * _bracket(alpha, d))
    Dth_den = (3 * om / (16 * d) * (1 + a2 - 0.75 * xi * Dxi) + 2 * (zeta - xi)
               - om / (d * (d + 2)) * _bracket(alpha, d))
    Delta_theta = 2 * xi ** (4.0 / 3.0) * Dxi / Dth_den      # = (d a2/d theta)_s / (1+q)
    Dtheta = (1 + Q) * Delta_theta
    return dict(xi=xi, a2=a2, zeta=zeta, gamma=gamma, theta=theta, Dxi=Dxi, Dtheta=Dtheta)


ALPHAS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.8)


def table(alphas=ALPHAS):
    rows = []
    for label, kw in (("xi*=1, beta=1/2", dict(xi=1.0)), ("threshold xi*=zeta*, gamma=0", dict(threshold=True))):
        for d in (2, 3):
            for a in alphas:
                s = steady_inputs(a, d, **kw)
                args = (a, d, s["xi"], s["a2"], s["zeta"], s["gamma"], s["theta"], s["Dxi"], s["Dtheta"])
                S = transport("standard", *args); M = transport("modified", *args)
                rows.append((label, d, a, s, S, M))
    return rows


if __name__ == "__main__":
    # self-checks of the closed forms
    for d in (2, 3):
        # elastic limit: nu_eta = 2/(d+2), nu_kappa = 2(d-1)/(d(d+2)) in both forms
        for f in FORMS:
            assert abs(nu_eta(f, 1.0, d, 0.0) - 2 / (d + 2)) < 1e-14
            assert abs(nu_kappa(f, 1.0, d, 0.0) - 2 * (d - 1) / (d * (d + 2))) < 1e-14
        assert abs(nu_gamma(1.0, d) - 2 * (d - 1) / (d * (d + 2))) < 1e-14
    pct = lambda m, s: 100.0 * (m - s) / s
    cur = None
    for label, d, a, s, S, M in table():
        if label != cur:
            cur = label
            print(f"\n{label}")
            print(f"{'d':>2} {'alpha':>5} {'a2':>9} | {'kappa S':>8} {'kappa M':>8} {'%':>6} | "
                  f"{'mu S':>8} {'mu M':>8} {'%':>6} | {'eta S':>8} {'eta M':>8} {'%':>6} | {'eD':>9}")
        print(f"{d:>2} {a:>5.2f} {s['a2']:>9.5f} | {S['kappa']:8.5f} {M['kappa']:8.5f} {pct(M['kappa'], S['kappa']):6.2f} | "
              f"{S['mu']:8.5f} {M['mu']:8.5f} {pct(M['mu'], S['mu']):6.2f} | "
              f"{S['eta']:8.5f} {M['eta']:8.5f} {pct(M['eta'], S['eta']):6.2f} | {S['eD']:9.6f}")
        assert S["eD"] == M["eD"]
    print("\nfree cooling (HCS) limit, a2 = van Noije-Ernst:")
    for d in (2, 3):
        for a in ALPHAS:
            S = transport_hcs("standard", a, d); M = transport_hcs("modified", a, d)
            print(f"d={d} alpha={a:.2f} a2={S['a2']: .5f}  eta* {S['eta']:.5f} {M['eta']:.5f}  "
                  f"kappa* {S['kappa']:.5f} {M['kappa']:.5f}  mu* {S['mu']:.5f} {M['mu']:.5f}")
