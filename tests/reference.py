"""Independent high-precision transcriptions used as references by the tests.

Written from the paper's *defining* equations (the moment equations and the
collisional moments (2.17)-(2.21)), in mpmath at 50 digits, without calling
imm_ns. Where a test compares imm_ns against these, the agreement checks the
algebra of the closed forms, not a copy of them.
"""
import mpmath as mp

mp.mp.dps = 50


def mpf(x):
    return mp.mpf(x) if not isinstance(x, mp.mpf) else x


def imm_rates(a, d):
    a, d = mpf(a), mpf(d)
    return dict(
        nu02=(1 + a) * (d + 1 - a) / (d * (d + 2)),
        nu21=(1 + a) * (5 * d + 4 - a * (d + 8)) / (4 * d * (d + 2)),
        nu40=(1 + a) * (12 * d + 9 - a * (4 * d + 17) + 3 * a**2 - 3 * a**3) / (8 * d * (d + 2)),
        lam1=(1 + a) ** 2 * (4 * d - 1 - 6 * a + 3 * a**2) / (8 * d**2),
        zeta=(1 - a**2) / (2 * d),
    )


def imm_a2_moments(a, d, xi):
    """Solution of the c^4 moment equation (3.12) for a2 (ratio of moments)."""
    r = imm_rates(a, d)
    d, xi = mpf(d), mpf(xi)
    return (2 * r["zeta"] - r["nu40"] + d / (d + 2) * r["lam1"]) / (r["nu40"] - 2 * (r["zeta"] - xi))


def imm_all(a, d, q, xi):
    """Every steady IMM coefficient from (3.12), (4.16) by l'Hopital, (4.11), (5.14)-(5.17)."""
    r = imm_rates(a, d)
    a, d, q, xi = mpf(a), mpf(d), mpf(q), mpf(xi)
    z = r["zeta"]
    g = (xi - z) / 2
    a2 = imm_a2_moments(a, d, xi)
    bT = g / xi if xi != 0 else mpf(0)          # beta T* = gamma*/xi* (4.11)
    # l'Hopital on (4.16): G'(xi) Delta = dF/dxi with F linear in a2
    Gp = xi * (2 * q * bT - 1 - q)
    Fa = 2 * z - r["nu40"] - 2 * xi
    delta = -2 * a2 / (Gp - Fa)
    theta = g * xi ** (-q / (1 + q)) if g != 0 else mpf(0)
    a2t = (1 + q) * xi ** ((1 + 2 * q) / (1 + q)) * delta / (z - r["nu40"] / 2 - xi)
    X = theta / (1 + q) * a2t
    c = 2 * (d - 1) / (d * (d + 2))
    eta = 2 / (d + 2) / (r["nu02"] + 2 * g)
    kappa = c * (1 + 2 * a2 - (1 + q) * xi * delta) / (r["nu21"] + g - (1 + q) * z)
    mu = (z * kappa + c * (a2 - X - xi * delta)) / (r["nu21"] + 3 * g)
    eD = -((2 * (1 + q) + d) / (2 * d) * xi * delta + X / 2) / (r["nu40"] + 4 * g)
    eta0 = 1 / (1 + (d + 2) / 2 * xi)
    kappa0 = 1 / (1 + d * (d + 2) / (4 * (d - 1)) * xi)
    return dict(a2=a2, Delta=delta, gamma=g, theta=theta, a2_theta=a2t, eta=eta, kappa=kappa, mu=mu, eD=eD,
                eta_ratio=eta / eta0, kappa_ratio=kappa / kappa0)


def ihs_all(a, d, xi, printed=False):
    """Appendix B transcribed literally (b1)-(b12) at 50 digits; ``printed`` selects the printed
    theta normalization (b8)-(b10) and (b12), otherwise the corrections of docs/errata.md."""
    a, d, xi = mpf(a), mpf(d), mpf(xi)
    a2 = 16 * (1 - a) * (1 - 2 * a**2) / (9 + 24 * d - a * (41 - 8 * d) + 30 * (1 - a) * a**2
                                          + 64 * d * (d + 2) / (1 + a) * xi)            # (b7)
    zeta = (1 - a**2) / (2 * d) * (1 + mpf(3) / 16 * a2)                               # (b6)
    g = (xi - zeta) / 2
    nu_eta = (3 - 3 * a + 2 * d) / (2 * d * (d + 2)) * (1 + a) * (1 + mpf(7) / 16 * a2)   # (b4)
    nu_k = 2 / (d * (d + 2)) * (1 + a) * ((d - 1) / 2 + mpf(3) / 16 * (d + 8) * (1 - a)
                                          + (296 + 217 * d - 3 * (160 + 11 * d) * a) / 256 * a2)  # (b5)
    br = mpf(3) / 32 * (10 * d + 39 + 10 * a**2) + ((d - 1) / (1 - a) if a != 1 else mpf(0))
    br_full = (1 - a**2) * br if a != 1 else 2 * (d - 1)       # (1-a^2)(d-1)/(1-a) -> 2(d-1)
    if printed:
        c = (mpf(2) ** 5 / (d + 2) ** 2) ** (mpf(1) / 3)
        theta = g * xi ** (mpf(1) / 3)                                                      # (b10) printed
        bt = c * theta * xi ** (mpf(-2) / 3) if xi != 0 else mpf(0)
        nu_g = -mpf(2) / (96 * (d + 2)) * (1 + a) * (30 * a**3 - 30 * a**2 + (105 + 24 * d) * a - 56 * d - 73)
    else:
        c = mpf(2)
        theta = g * xi ** (mpf(-1) / 3) if g != 0 else mpf(0)
        bt = 2 * g / xi if xi != 0 else mpf(0)
        nu_g = (1 + a) * (73 + 56 * d - (105 + 24 * d) * a + 30 * a**2 * (1 - a)) / (32 * d * (d + 2))
    dxi = a2 / (mpf(19) / (32 * d) * (1 - a**2) - (1 + bt) / 4 * xi - br_full / (2 * d * (d + 2)))   # (b8)
    dth = c * xi ** (mpf(4) / 3) * dxi / (mpf(3) / (16 * d) * (1 - a**2) * (1 + a2 - mpf(3) / 4 * xi * dxi)
                                          + 2 * (zeta - xi) - br_full / (d * (d + 2)))           # (b9)
    k0 = 2 * (d - 1) / (d * (d + 2))
    eta = 2 / (d + 2) / (nu_eta + 2 * g)                                                  # (b1)
    kappa = k0 * (1 + 2 * a2 - mpf(3) / 2 * xi * dxi) / (
        nu_k + xi / 2 * (1 + mpf(9) / (32 * d) * (1 - a**2) * dxi) - 2 * zeta)           # (b2)
    mu = (kappa * (zeta - 3 * (1 - a**2) / (32 * d) * (theta * dth + xi * dxi))
          + k0 * (a2 - theta * dth - xi * dxi)) / (nu_k + 3 * g)                          # (b3)
    eD = -((d + 3) / (2 * d) * xi * dxi + theta * dth / 2) / (nu_g + 4 * g)               # (b11)
    eta0 = 1 / (1 + (d + 2) / 2 * xi)
    kappa0 = 1 / (1 + d * (d + 2) / (4 * (d - 1)) * xi)
    a2_theta = mpf(3) / 2 * dth if not printed else None
    return dict(a2=a2, zeta=zeta, gamma=g, Delta=dxi, a2_theta=a2_theta, eta=eta, kappa=kappa, mu=mu, eD=eD,
                eta_ratio=eta / eta0, kappa_ratio=kappa / kappa0)


def ihs_threshold(a, d):
    """IHS xi*_s = zeta*_s with a2 of (b7): the fixed point at 50 digits."""
    a, d = mpf(a), mpf(d)

    def fixed(x):
        z = (1 - a**2) / (2 * d) * (1 + mpf(3) / 16 * x)
        return x - 16 * (1 - a) * (1 - 2 * a**2) / (9 + 24 * d - a * (41 - 8 * d) + 30 * (1 - a) * a**2
                                                     + 64 * d * (d + 2) / (1 + a) * z)
    a2 = mp.findroot(fixed, mpf(0), tol=mpf(10) ** -45)
    return (1 - a**2) / (2 * d) * (1 + mpf(3) / 16 * a2)


def imm_free_cooling(a, d, q):
    """The undriven (gamma* = xi* = 0) IMM coefficients (5.11)-(5.13), with a2 of the homogeneous
    cooling state as the ratio of moments (3.12) at xi* = 0."""
    r = imm_rates(a, d)
    d, q = mpf(d), mpf(q)
    z, n21 = r["zeta"], r["nu21"]
    a2 = imm_a2_moments(a, d, 0)
    eta = 2 / (d + 2) / (r["nu02"] - (1 - q) * z)                                    # (5.11)
    kappa = 2 * (d - 1) / (d * (d + 2)) * (1 + 2 * a2) / (n21 - 2 * z)               # (5.12)
    mu = kappa / (1 + 2 * a2) * (z + n21 * a2) / (n21 - (2 - q) * z)                 # (5.13)
    return dict(a2_free_cooling=a2, eta_free_cooling=eta, kappa_free_cooling=kappa, mu_free_cooling=mu)


def imm_denominators(a, d, q, xi):
    """The denominators of (4.17) (l'Hopital of (4.16): G'(xi) - dF/da2, up to the factor -2) and
    (5.15) at the steady state, and of (5.12), (5.13); ``xi = 'threshold'`` means xi*_s = zeta*_s."""
    r = imm_rates(a, d)
    q = mpf(q)
    z = r["zeta"]
    xi = z if xi == "threshold" else mpf(xi)
    g = (xi - z) / 2
    return {"Eq. (4.17)": z - r["nu40"] / 2 - q * g - (1 - q) * xi / 2,
            "Eq. (5.15)": r["nu21"] + g - (1 + q) * z,
            "Eq. (5.12)": r["nu21"] - 2 * z,
            "Eq. (5.13)": r["nu21"] - (2 - q) * z}
