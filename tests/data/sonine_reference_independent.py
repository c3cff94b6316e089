"""Independent reference: steady-state Navier-Stokes coefficients of a driven dilute IHS gas
in the standard and the modified first Sonine approximations.

Standalone (numpy only; nothing from imm_ns).  Derivation, checks and the table printed by the
self-test: docs/sonine_independent.md.

System: smooth inelastic hard disks/spheres (d = 2, 3), constant restitution alpha, driven by
the bath of the paper (drag -gamma_b V plus white noise xi_b, Eqs. 3.1, 4.10-4.12), dilute
Boltzmann equation, first Chapman-Enskog order, steady reference state (Lambda* = 0).
Frequencies are reduced with nu = (d+2) nu_0 / 2 (Eq. 2.12.2); q = 1/2 (IHS-like T^(1/2)).

The two approximations differ ONLY in the a2 coefficients of the collision frequencies
nu*_eta and nu*_kappa:

  standard (trial functions f_M x polynomial; Brey-Dufty-Kim-Santos 1998, Garzo-Dufty 1999)
      nu*_eta   = (1+a)(2d+3-3a)/(2d(d+2)) * (1 - a2/32)
      nu*_kappa = 2(1+a)/(d(d+2)) * [ (d-1)/2 + 3(d+8)(1-a)/16 + (4+5d-3(4-d)a) a2/512 ]
  modified (trial functions f^(0) x polynomial; Garzo-Santos-Montanero 2007)
      nu*_eta   = (1+a)(2d+3-3a)/(2d(d+2)) * (1 + 7 a2/16)
      nu*_kappa = 2(1+a)/(d(d+2)) * [ (d-1)/2 + 3(d+8)(1-a)/16 + (296+217d-3(160+11d)a) a2/256 ]

(the modified heat-flux trial function is f^(0) V [c^2 - (d+2)(1+a2)/2], i.e. the first Sonine
polynomial orthogonalized against V with the weight f^(0), so that the solubility condition
int V f^(1) = 0 holds; `heat_polynomial="plain"` gives the alternative f^(0) V [c^2 - (d+2)/2],
which violates it at O(a2) -- for comparison only, see the doc).
"""
import numpy as np

Q = 0.5  # nu ~ n T^q with q = 1/2


def collision_frequencies(form, alpha, d, a2, heat_polynomial="orthogonal"):
    """(nu*_eta, nu*_kappa, nu*_gamma) in units of nu = (d+2) nu_0/2, first order in a2."""
    a = alpha
    eta0 = (1 + a) * (2 * d + 3 - 3 * a) / (2 * d * (d + 2))
    k_pref = 2 * (1 + a) / (d * (d + 2))
    k0 = (d - 1) / 2 + 3 * (d + 8) * (1 - a) / 16
    if form == "standard":
        nu_eta = eta0 * (1 - a2 / 32)
        nu_kappa = k_pref * (k0 + (4 + 5 * d - 3 * (4 - d) * a) * a2 / 512)
    elif form == "modified":
        nu_eta = eta0 * (1 + 7 * a2 / 16)
        if heat_polynomial == "orthogonal":
            x = (296 + 217 * d - 3 * (160 + 11 * d) * a) / 256
        elif heat_polynomial == "plain":  # f0 V (c^2-(d+2)/2), normalized by its heat flux
            x = (168 + 41 * d - 56 * d**2 - (224 - 79 * d + 8 * d**2) * a) / 256
        else:
            raise ValueError(heat_polynomial)
        nu_kappa = k_pref * (k0 + x * a2)
    else:
        raise ValueError("form must be 'standard' or 'modified'")
    # decay rate of the fourth moment of f^(1) (a2 -> 0; e_D is O(a2) so O(a2) terms would be
    # O(a2^2) in e_D): linearized <c^4> collisional rate minus 3/8 zeta_0* from zeta^(1)
    nu_gamma = (1 + a) * (73 + 56 * d - (105 + 24 * d) * a + 30 * a**2 * (1 - a)) / (32 * d * (d + 2))
    return nu_eta, nu_kappa, nu_gamma


def transport(form, alpha, d, xi, a2, zeta, gamma, theta, Dxi, Dtheta, heat_polynomial="orthogonal"):
    """Reduced steady-state transport coefficients of the driven dilute IHS gas.

    Parameters (all steady-state values, the paper's units: frequencies / nu, nu = (d+2)nu_0/2)
    ----------
    form   : "standard" (Maxwellian trial functions) or "modified" (f^(0) trial functions).
    alpha  : coefficient of normal restitution.
    d      : dimension (2 or 3; the formulas hold for any d >= 2).
    xi     : xi*_s = m xi_b^2 / (T_s nu_s), reduced noise strength (Eq. 3.8).
    a2     : a_{2,s}, fourth cumulant of f^(0) (Eq. 3.10; first Sonine value, Eq. b7 / threshold).
    zeta   : zeta*_s = zeta_s/nu_s, the full cooling rate, (1-alpha^2)/(2d) (1 + 3 a2/16) (Eq. b6).
    gamma  : gamma*_s = gamma_b/(m nu_s); at the steady state (xi - zeta)/2 (Eq. 3.9.1).
    theta  : theta_s of Eq. (4.12) with q = 1/2 (gamma* = theta xi*^(1/3), Eq. 4.11).
    Dxi    : (d a2 / d xi*)_s, at fixed theta.
    Dtheta : (d a2 / d theta)_s, at fixed xi*, theta as in Eq. (4.12) (NOT divided by 1+q).
             Only the scale-free product theta*Dtheta enters.
    heat_polynomial : only for form="modified": "orthogonal" (default, GSM 2007) or "plain".

    Returns dict(eta=eta*_s, kappa=kappa*_s, mu=mu*_s, eD=e*_D), with eta_0 = (d+2)p/(2 nu),
    kappa_0 = d(d+2)/(2(d-1)) eta_0/m, mu* = n mu/(kappa_0 T), e_D = e*_D nu^-1 div U (Eq. 5.9).
    """
    nu_eta, nu_kappa, nu_gamma = collision_frequencies(form, alpha, d, a2, heat_polynomial)
    zeta0 = (1 - alpha**2) / (2 * d)          # zeta* at a2 = 0; d zeta*/d a2 = 3 zeta0/16
    dz = 3 * zeta0 / 16
    tDth = theta * Dtheta / (1 + Q)            # theta/(1+q) (d a2/d theta)_s
    c = 2 * (d - 1) / (d * (d + 2))
    eta = 2 / (d + 2) / (nu_eta + 2 * gamma)
    # T d/dT of Lambda = xi nu - 2 gamma_b/m - zeta(n, T, a2(xi, theta)) at fixed n:
    #   -(xi + q zeta) + (1+q) dz xi Dxi;  (b2): 3 gamma - xi - q zeta = xi/2 - 2 zeta at steady state
    kappa = c * (1 + 2 * a2 - (1 + Q) * xi * Dxi) / (
        nu_kappa + 3 * gamma - xi - Q * zeta + (1 + Q) * dz * xi * Dxi)
    # -n d/dn of Lambda: zeta - dz (xi Dxi + theta Dtheta/(1+q))
    mu = (kappa * (zeta - dz * (xi * Dxi + tDth)) + c * (a2 - tDth - xi * Dxi)) / (nu_kappa + 3 * gamma)
    eD = -((2 * (1 + Q) + d) / (2 * d) * xi * Dxi + 0.5 * tDth) / (nu_gamma + 4 * gamma)
    return dict(eta=eta, kappa=kappa, mu=mu, eD=eD)


def free_cooling(form, alpha, d, heat_polynomial="orthogonal"):
    """Undriven gas (xi* = gamma* = 0) in nu_0 units, the published convention:
    eta* = 1/(nu_eta - zeta/2), kappa* = (d-1)/d (1+2a2)/(nu_kappa - 2 zeta),
    mu* = 2 zeta/(2 nu_kappa - 3 zeta) [kappa* + (d-1) a2/(d zeta)], a2 of van Noije-Ernst."""
    a = alpha
    a2 = 16 * (1 - a) * (1 - 2 * a**2) / (9 + 24 * d - a * (41 - 8 * d) + 30 * (1 - a) * a**2)
    u = (d + 2) / 2                             # nu / nu_0
    nu_eta, nu_kappa, _ = collision_frequencies(form, alpha, d, a2, heat_polynomial)
    nu_eta, nu_kappa = nu_eta * u, nu_kappa * u
    zeta = (d + 2) * (1 - a**2) / (4 * d) * (1 + 3 * a2 / 16)
    eta = 1 / (nu_eta - zeta / 2)
    kappa = (d - 1) / d * (1 + 2 * a2) / (nu_kappa - 2 * zeta)
    mu = 2 * zeta / (2 * nu_kappa - 3 * zeta) * (kappa + (d - 1) * a2 / (d * zeta))
    return dict(a2=a2, eta=eta, kappa=kappa, mu=mu)


def check_collision_integrals(alpha, d, nh=8, ngl=48, L=14.0):
    """Numerical quadrature of the collision integrals behind collision_frequencies (numpy only).

    Weak form: int psi(v1) J[v1|F,G] = sigma^(d-1) int dv1 dv2 F(v1) G(v2) int dsigma
    Theta(sigma.g)(sigma.g)[psi(v1*) - psi(v1)], v1* = v1 - (1+alpha)/2 (sigma.g) sigma.
    Reduced velocities c = V/v0; c1 = C + g/2, c2 = C - g/2 with C ~ N(0, 1/4), g ~ N(0, 1);
    sigma fixed to e1 (joint rotational invariance), C and g_perp by Gauss-Hermite, g_par > 0 by
    Gauss-Legendre on [0, L].  Returns the a2^0 and a2^1 coefficients of nu*_eta, nu*_kappa (both
    forms) and nu*_gamma, in units of nu, for comparison with the closed forms."""
    import itertools
    from numpy.polynomial.hermite_e import hermegauss
    from numpy.polynomial.legendre import leggauss
    xh, wh = hermegauss(nh); wh = wh / np.sqrt(2 * np.pi)
    xl, wl = leggauss(ngl); xl = (xl + 1) * L / 2; wl = wl * L / 2
    wl = wl * np.exp(-xl**2 / 2) / np.sqrt(2 * np.pi) * xl
    Cs = np.array(list(itertools.product(xh, repeat=d))) / 2.0
    WC = np.prod(np.array(list(itertools.product(wh, repeat=d))), axis=1)
    Ps = np.array(list(itertools.product(xh, repeat=d - 1)))
    WP = np.prod(np.array(list(itertools.product(wh, repeat=d - 1))), axis=1)
    S1 = lambda x: x - (d + 2) / 2
    S2 = lambda x: x**2 / 2 - (d + 2) * x / 2 + d * (d + 2) / 8
    one = lambda x: np.ones_like(x)
    dot = lambda a, b: np.einsum("ij,ij->i", a, b)
    DD = lambda a, b: dot(a, b)**2 - dot(a, a) * dot(b, b) / d       # sum_ij D_ij(a) D_ij(b)
    H = lambda a, b: dot(a, a) * dot(a, b)                            # sum_i a^2 a_i b_i
    Q4 = lambda a, b: dot(a, a)**2
    jobs = {"eta_0": (DD, one, one), "eta_op": (DD, one, S2), "eta_tr": (DD, S2, one),
            "k_0": (H, S1, one), "k_op": (H, S1, S2), "k_tr": (H, lambda x: S1(x) * S2(x), one),
            "k_mom": (H, one, one), "four": (Q4, S2, one)}
    tot = dict.fromkeys(jobs, 0.0)
    for gpar, wpar in zip(xl, wl):
        gv = np.concatenate([np.full((len(Ps), 1), gpar), Ps], axis=1)
        C = np.repeat(Cs, len(Ps), axis=0); g = np.tile(gv, (len(Cs), 1))
        w = np.repeat(WC, len(Ps)) * np.tile(WP, len(Cs)) * wpar
        c1, c2 = C + g / 2, C - g / 2
        c1s = c1.copy(); c1s[:, 0] -= (1 + alpha) / 2 * g[:, 0]
        x1, x2 = dot(c1, c1), dot(c2, c2)
        for key, (psi, trial, other) in jobs.items():   # int psi L[f_M trial], field f_M other
            e = (trial(x1) * other(x2) * (psi(c1s, c1) - psi(c1, c1))
                 + other(x1) * trial(x2) * (psi(c1s, c2) - psi(c1, c2)))
            tot[key] += -np.sum(w * e)
    u = (d + 2) / 2
    I = {k: v * np.sqrt(2 * np.pi) * (d + 2) / 4 / u for k, v in tot.items()}  # units n nu
    Deta, D4 = (d - 1) * (d + 2) / 4, d * (d + 2) / 4
    r = {}
    r["nu_eta_0"] = I["eta_0"] / Deta
    r["nu_eta_1_standard"] = I["eta_op"] / Deta
    r["nu_eta_1_modified"] = (I["eta_op"] + I["eta_tr"]) / Deta - r["nu_eta_0"]
    r["nu_kappa_0"] = I["k_0"] / D4
    r["nu_kappa_1_standard"] = I["k_op"] / D4
    r["nu_kappa_1_modified"] = ((I["k_op"] + I["k_tr"] - (d + 2) / 2 * I["k_mom"]) / D4
                                - (d + 8) / 2 * r["nu_kappa_0"])
    r["nu_gamma"] = I["four"] / D4 - 3 * (1 - alpha**2) / (2 * d) / 8
    return r


# Steady-state inputs of the self-test table, produced with the project's package (read-only):
#   a2 = ihs.kurtosis_steady(al, d, 1.0) [xi*=1] or ihs.kurtosis_threshold(al, d) [xi*=zeta*],
#   zeta = ihs.cooling_rate(al, d, a2), gamma = ihs.drag_steady(...), theta = ihs.theta_steady(...),
#   Dxi = ihs.kurtosis_xi_derivative(...), Dtheta = ihs.kurtosis_theta_derivative(...).
# columns: case, d, alpha, xi, a2, zeta, gamma, theta, Dxi, Dtheta
STEADY_INPUTS = [
    ('xi=1', 2, 0.2, 1.0, 0.024552429667519183, 0.24110485933503836, 0.37944757033248083, 0.37944757033248083, -0.0435443514528108, 0.058295131608797894),
    ('xi=1', 2, 0.3, 1.0, 0.020627255717363475, 0.22837988137669377, 0.38581005931165313, 0.38581005931165313, -0.035974375899390454, 0.047856434292270024),
    ('xi=1', 2, 0.4, 1.0, 0.015707626943860083, 0.21061848781091447, 0.39469075609454274, 0.39469075609454274, -0.026908785584342426, 0.03558236713534526),
    ('xi=1', 2, 0.5, 1.0, 0.010267379679144385, 0.18786096256684492, 0.40606951871657754, 0.40606951871657754, -0.017273746195383775, 0.022725024522890408),
    ('xi=1', 2, 0.6, 1.0, 0.0048918977942782275, 0.16014675693382838, 0.4199266215330858, 0.4199266215330858, -0.0080896148756461, 0.010604468275531007),
    ('xi=1', 2, 0.8, 1.0, -0.0027545122900982408, 0.08995351760510457, 0.4550232411974477, 0.4550232411974477, 0.004434966620553235, -0.0058164655133269225),
    ('xi=1', 3, 0.2, 1.0, 0.013403751593516665, 0.1604021125478055, 0.4197989437260973, 0.4197989437260973, -0.024016778852651906, 0.032844045226948365),
    ('xi=1', 3, 0.3, 1.0, 0.011251433617276726, 0.15198662931015794, 0.42400668534492103, 0.42400668534492103, -0.019831767425739888, 0.02693855943763751),
    ('xi=1', 3, 0.4, 1.0, 0.008558008525047007, 0.1402246477237825, 0.42988767613810874, 0.42988767613810874, -0.014822856739690811, 0.02000084634290837),
    ('xi=1', 3, 0.5, 1.0, 0.005584642233856894, 0.12513089005235603, 0.437434554973822, 0.437434554973822, -0.009499986663837081, 0.012737846620895424),
    ('xi=1', 3, 0.6, 1.0, 0.0026543429316269705, 0.10671975352529922, 0.44664012323735036, 0.44664012323735036, -0.004434843711751948, 0.005912981441589188),
    ('xi=1', 3, 0.8, 1.0, -0.0014820369185982408, 0.059983327084665757, 0.4700083364576671, 0.4700083364576671, 0.0023958726622523197, -0.0031701821187254354),
    ('thr', 2, 0.2, 0.24337954999473554, 0.07510111099412338, 0.24337954999473554, 0.0, 0.0, -0.4060180389884151, 0.2589294938189149),
    ('thr', 2, 0.3, 0.2302573627090629, 0.06464147010257486, 0.2302573627090629, 0.0, 0.0, -0.34375210306855686, 0.2063279321091313),
    ('thr', 2, 0.4, 0.21201730126388588, 0.05123304797170522, 0.21201730126388588, 0.0, 0.0, -0.27050904940301773, 0.14969702554989164),
    ('thr', 2, 0.5, 0.18874804749667334, 0.03550001768315323, 0.18874804749667334, 0.0, 0.0, -0.18828462329670773, 0.09360600759987296),
    ('thr', 2, 0.6, 0.16055027791375764, 0.01834259712525355, 0.16055027791375764, 0.0, 0.0, -0.09920946647196074, 0.042737809587668055),
    ('thr', 2, 0.8, 0.08977220409241869, -0.013499016745557878, 0.08977220409241869, 0.0, 0.0, 0.08130900568780008, -0.02096003596049133),
    ('thr', 3, 0.2, 0.16169912079215212, 0.056637359738403864, 0.16169912079215212, 0.0, 0.0, -0.40856591193502534, 0.21170552401657108),
    ('thr', 3, 0.3, 0.15303547634562467, 0.04813396673259025, 0.15303547634562467, 0.0, 0.0, -0.33519593532570013, 0.16168978668760856),
    ('thr', 3, 0.4, 0.14098620908569823, 0.03756986993136197, 0.14098620908569823, 0.0, 0.0, -0.25444379830362596, 0.11170436460003046),
    ('thr', 3, 0.5, 0.12559853264353127, 0.025537392790667697, 0.12559853264353127, 0.0, 0.0, -0.1696382954476922, 0.06581965425575985),
    ('thr', 3, 0.6, 0.10692400039016331, 0.012866686174831376, 0.10692400039016331, 0.0, 0.0, -0.08468769485207671, 0.02785119795339055),
    ('thr', 3, 0.8, 0.0599023141287385, -0.008683188556577442, 0.0599023141287385, 0.0, 0.0, 0.05845274143241496, -0.010609290091577985),
]


def _table(rows):
    out = []
    hdr = ("case", "d", "alpha", "a2", "eta_S", "eta_M", "d_eta%", "kappa_S", "kappa_M", "d_kappa%",
           "mu_S", "mu_M", "d_mu%", "eD")
    out.append("| " + " | ".join(hdr) + " |")
    out.append("|" + "---|" * len(hdr))
    for case, d, al, xi, a2, zeta, gamma, theta, Dxi, Dth in rows:
        s = transport("standard", al, d, xi, a2, zeta, gamma, theta, Dxi, Dth)
        m = transport("modified", al, d, xi, a2, zeta, gamma, theta, Dxi, Dth)
        assert abs(s["eD"] - m["eD"]) < 1e-15
        pct = lambda k: 100 * (m[k] - s[k]) / s[k]
        out.append("| %s | %d | %.1f | %.5f | %.5f | %.5f | %+.2f | %.5f | %.5f | %+.2f | %.5f | %.5f | %+.2f | %.5f |" % (
            case, d, al, a2, s["eta"], m["eta"], pct("eta"), s["kappa"], m["kappa"], pct("kappa"),
            s["mu"], m["mu"], pct("mu"), s["eD"]))
    return "\n".join(out)


if __name__ == "__main__":
    # 1) free-cooling limit against the published first-Sonine collision frequencies
    for d in (2, 3):
        for al in (0.5, 0.8):
            s, m = free_cooling("standard", al, d), free_cooling("modified", al, d)
            print("free cooling d=%d alpha=%.1f a2=%.5f  standard eta,kappa,mu = %.5f %.5f %.5f   "
                  "modified = %.5f %.5f %.5f" % (d, al, s["a2"], s["eta"], s["kappa"], s["mu"],
                                                 m["eta"], m["kappa"], m["mu"]))
    # 2) elastic limit (Eq. 5.19): eta* = 1/(1+(d+2)xi/2), kappa* = 1/(1+d(d+2)xi/(4(d-1)))
    for d in (2, 3):
        for form in ("standard", "modified"):
            r = transport(form, 1.0, d, 1.0, 0.0, 0.0, 0.5, 0.5, 0.0, 0.0)
            assert abs(r["eta"] - 1 / (1 + (d + 2) / 2)) < 1e-14
            assert abs(r["kappa"] - 1 / (1 + d * (d + 2) / (4 * (d - 1)))) < 1e-14
            assert r["mu"] == 0 and r["eD"] == 0
    print("elastic limit (5.19): ok")
    # 3) collision integrals: quadrature vs closed forms
    for d in (2, 3):
        al = 0.3
        r = check_collision_integrals(al, d)
        e = 1e-7
        fs = [(x - y) / e for x, y in zip(collision_frequencies("standard", al, d, e), collision_frequencies("standard", al, d, 0))]
        fm = [(x - y) / e for x, y in zip(collision_frequencies("modified", al, d, e), collision_frequencies("modified", al, d, 0))]
        c0 = collision_frequencies("standard", al, d, 0)
        ref = {"nu_eta_0": c0[0], "nu_eta_1_standard": fs[0], "nu_eta_1_modified": fm[0],
               "nu_kappa_0": c0[1], "nu_kappa_1_standard": fs[1], "nu_kappa_1_modified": fm[1], "nu_gamma": c0[2]}
        worst = max(abs(r[k] - ref[k]) for k in ref)
        print("quadrature vs closed forms, d=%d alpha=%.1f: max |diff| = %.1e" % (d, al, worst))
        assert worst < 1e-6
    # 4) the table
    print(_table(STEADY_INPUTS))
