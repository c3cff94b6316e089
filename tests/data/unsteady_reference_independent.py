#!/usr/bin/env python3
"""
High-precision reference for the *normal* (hydrodynamic) solution of the unsteady
first-order Chapman-Enskog problem of driven inelastic Maxwell models
(Chamorro, Garzo, Vega Reyes), at fixed theta, as functions of xi* (independent re-derivation).

Equations solved (all in the form  G(xi) y' + Q_y(xi) y = S_y(xi),  ' = d/dxi at fixed theta):
   G = (1+q) xi D,  D = -Lambda* = zeta* + 2 theta xi^p - xi,  p = q/(1+q),  gamma* = theta xi^p
   a2  : Q = R = nu40 - 2 zeta + 2 xi                          S = N0 = d lam1/(d+2) + 2 zeta - nu40
   b=da2/dtheta : Q = R                                        S = -2(1+q) xi^p X,   X = xi a2'
   eta : Q = (1-q)Lambda + nu02 + 2 gamma                      S = 2/(d+2)
   kap : Q = (2-q)Lambda - xi - q zeta + nu21 + 3 gamma        S = c[1 + 2 a2 - (1+q) X]
   mu  : Q = (2-q)Lambda + nu21 + 3 gamma                      S = zeta kap + c[a2 - X - theta b/(1+q)]
   eD  : Q = (2-q)Lambda + nu40 + 4 gamma                      S = -(2(1+q)+d)/(2d) X - theta b/(2(1+q))
   c = 2(d-1)/(d(d+2)).
Normal solution = pull-back attractor of the homogeneous time evolution:
   xi < xi_s : the solution regular at xi -> 0   (unique iff Q_y(0) > 0)
   xi > xi_s : the solution regular at xi -> oo  (unique iff lim Q_y/xi > 0)
   xi = xi_s : limit value (steady algebraic formulas), unique iff every needed exponent k_y > 0
               and k_a2 > 1.
Method: variable w = xi^(1/B) (left) or u = xi^(-1/B) (right), p = A/B, so that every coefficient
is a polynomial; Frobenius series at the singular end, then analytic continuation by Taylor
re-expansion (step = 1/2 of the distance to the nearest singularity).
Usage: reference.py --table                        (writes reference_values.csv)
       reference.py d q alpha theta xi            (q must be rational, e.g. 0.5 or 1/2)
       reference.py d q alpha theta --ratio x     (xi = x * xi_s)
"""
import sys
from fractions import Fraction
import mpmath as mp

mp.mp.dps = 45
NTERMS = 130

class Model:
    def __init__(self, d, q, alpha, theta):
        self.d = mp.mpf(d); fq = Fraction(str(q)).limit_denominator(1000)
        self.q = mp.mpf(fq.numerator) / fq.denominator
        fp = fq / (1 + fq)                    # p = q/(1+q) = A/B
        self.A, self.B = fp.numerator, fp.denominator
        self.p = mp.mpf(self.A) / self.B
        self.alpha = mp.mpf(alpha); self.theta = mp.mpf(theta)
        d, a = self.d, self.alpha
        self.zeta = (1 - a**2) / (2*d)
        self.nu02 = (1+a)*(d+1-a)/(d*(d+2))
        self.nu21 = (1+a)*(5*d+4-a*(d+8))/(4*d*(d+2))
        self.nu40 = (1+a)*(12*d+9-a*(4*d+17)+3*a**2-3*a**3)/(8*d*(d+2))
        self.lam1 = (1+a)**2*(4*d-1-6*a+3*a**2)/(8*d**2)
        self.N0 = d*self.lam1/(d+2) + 2*self.zeta - self.nu40
        self.c = 2*(d-1)/(d*(d+2))
        # steady point: w^B - 2 theta w^A - zeta = 0 (unique positive root), xi_s = w_s^B
        f = lambda w: w**self.B - 2*self.theta*w**self.A - self.zeta
        hi = mp.mpf(1)
        while f(hi) < 0: hi *= 2
        self.ws = mp.findroot(f, (mp.mpf(0), hi), solver='anderson')
        self.ws = mp.findroot(f, self.ws)
        self.xis = self.ws**self.B
        self.gs = self.theta*self.xis**self.p              # = (xi_s - zeta)/2
        self.lamT = self.xis + self.q*self.zeta             # temperature relaxation rate at xi_s

    # ---- polynomial helpers: dict exponent->coef in variable z, shifted to z=c+t ----
    @staticmethod
    def shift(poly, c, n):
        out = [mp.mpf(0)]*n
        for e, co in poly.items():
            for j in range(0, min(e, n-1)+1):
                out[j] += co*mp.binomial(e, j)*c**(e-j)
        return out

    def coeff_polys(self, side):
        """Return E, and Q-polys, and polynomials needed for sources, as dicts in z."""
        A, B, q, th, z = self.A, self.B, self.q, self.theta, self.zeta
        def add(*ds):
            r = {}
            for dd in ds:
                for e, v in dd.items(): r[e] = r.get(e, 0) + v
            return r
        def sc(s, dd): return {e: s*v for e, v in dd.items()}
        if side == 'L':   # z = w, xi = z^B, xi^p = z^A ; multiply nothing
            XI = {B: mp.mpf(1)}; XIP = {A: mp.mpf(1)}; ONE = {0: mp.mpf(1)}
            sig = 1
        else:             # z = u, xi = z^-B, xi^p = z^-A ; multiply eq. by z^B
            XI = {0: mp.mpf(1)}; XIP = {B-A: mp.mpf(1)}; ONE = {B: mp.mpf(1)}
            sig = -1
        D = add(sc(z, ONE), sc(2*th, XIP), sc(-1, XI))
        LAM = sc(-1, D)
        E = sc(sig*(1+q)/B, D)                         # E z y_z + Qt y = St
        Q = {
         'a2': add(sc(self.nu40-2*z, ONE), sc(2, XI)),
         'eta': add(sc(1-q, LAM), sc(self.nu02, ONE), sc(2*th, XIP)),
         'kap': add(sc(2-q, LAM), sc(-1, XI), sc(-q*z+self.nu21, ONE), sc(3*th, XIP)),
         'mu': add(sc(2-q, LAM), sc(self.nu21, ONE), sc(3*th, XIP)),
         'eD': add(sc(2-q, LAM), sc(self.nu40, ONE), sc(4*th, XIP)),
        }
        Q['b'] = Q['a2']
        return E, Q, ONE, XIP, sig

    def singular_points(self, side):
        E, _, _, _, _ = self.coeff_polys(side)
        deg = max(E.keys()); coefs = [E.get(e, 0) for e in range(deg, -1, -1)]
        while coefs and coefs[0] == 0: coefs.pop(0)
        roots = mp.polyroots(coefs, maxsteps=200, extraprec=200) if len(coefs) > 1 else []
        return [mp.mpc(0)] + [mp.mpc(r) for r in roots]

    # ---- Taylor/Frobenius series of the whole system about z = c ----
    def series(self, side, c, init=None, n=NTERMS, smooth_at_c=False):
        """If init is None: c must be a singular point (P0=0) and the Frobenius-regular
        (analytic) solution is built.  Else init = dict of values at c (regular point)."""
        E, Q, ONE, XIP, sig = self.coeff_polys(side)
        Ez = {e+1: v for e, v in E.items()}            # E(z)*z
        P = self.shift(Ez, c, n+2)
        singular = (init is None)
        Qs = {k: self.shift(v, c, n+2) for k, v in Q.items()}
        one = self.shift(ONE, c, n+2); xip = self.shift(XIP, c, n+2)
        th, q, d, cc = self.theta, self.q, self.d, self.c
        def mul(x, y, N):
            return [mp.fsum(x[i]*y[N_-i] for i in range(N_+1)) for N_ in range(N)]
        def solve(Qp, S, y0):
            y = [mp.mpf(0)]*(n+2)
            if singular:
                for N in range(n+1):
                    s = S[N] - mp.fsum((P[j+1]*(N-j) + Qp[j])*y[N-j] for j in range(1, N+1)) \
                        - mp.fsum(P[j]*0 for j in range(0))
                    # coefficient of t^N: sum_j [P_{j+1}(N-j) + Q_j] y_{N-j}  (P0 = 0)
                    den = P[1]*N + Qp[0]
                    # den == 0: resonant/free coefficient (non-unique case, flagged NaN later)
                    y[N] = s/den if den != 0 else mp.mpf(0)
            else:
                y[0] = y0
                for N in range(n+1):
                    s = S[N] - mp.fsum(Qp[j]*y[N-j] for j in range(N+1)) \
                        - mp.fsum(P[j]*(N-j+1)*y[N-j+1] for j in range(1, N+1))
                    y[N+1] = s/(P[0]*(N+1))
            return y
        ser = {}
        ser['a2'] = solve(Qs['a2'], [self.N0*v for v in one], None if singular else init['a2'])
        a2 = ser['a2']
        # X = xi a2_xi = (sig/B) z a2_z ; series of z a2_z about c: c*(N+1)a_{N+1} + N a_N
        X = [sig*(c*(N+1)*a2[N+1] + N*a2[N])/self.B for N in range(n+1)] + [0]
        if singular and False: pass
        ser['X'] = X
        Sb = [-2*(1+q)*v for v in mul(xip, X, n+1)] + [0]
        ser['b'] = solve(Qs['b'], Sb, None if singular else init['b'])
        ser['eta'] = solve(Qs['eta'], [2/(d+2)*v for v in one], None if singular else init['eta'])
        oa = mul(one, a2, n+1); oX = mul(one, X, n+1); ob = mul(one, ser['b'], n+1)
        Sk = [cc*(one[N] + 2*oa[N] - (1+q)*oX[N]) for N in range(n+1)] + [0]
        ser['kap'] = solve(Qs['kap'], Sk, None if singular else init['kap'])
        Sm = [self.zeta*ser['kap'][N] + cc*(oa[N] - oX[N] - th*ob[N]/(1+q)) for N in range(n+1)] + [0]
        # careful: on the right side the equation was multiplied by z^B, so zeta*kap must carry z^B:
        if side == 'R':
            ok = mul(one, ser['kap'], n+1)
            Sm = [self.zeta*ok[N] + cc*(oa[N] - oX[N] - th*ob[N]/(1+q)) for N in range(n+1)] + [0]
        ser['mu'] = solve(Qs['mu'], Sm, None if singular else init['mu'])
        Se = [-(2*(1+q)+d)/(2*d)*oX[N] - th*ob[N]/(2*(1+q)) for N in range(n+1)] + [0]
        ser['eD'] = solve(Qs['eD'], Se, None if singular else init['eD'])
        return ser

    @staticmethod
    def evalser(s, t, n=NTERMS):
        return mp.polyval(list(reversed(s[:n+1])), t)

    def continue_to(self, side, zt):
        """Normal solution on branch 'side' evaluated at z = zt (real, 0 < zt < z_s)."""
        sing = self.singular_points(side)
        names = ['a2', 'b', 'eta', 'kap', 'mu', 'eD', 'X']
        c = mp.mpf(0); ser = self.series(side, c)
        while True:
            r = min(abs(s - c) for s in sing if abs(s - c) > mp.mpf(10)**(-30))
            h = r/2
            if zt - c <= h:
                return {k: self.evalser(ser[k], zt - c) for k in names}
            c_new = c + h
            init = {k: self.evalser(ser[k], h) for k in names}
            c = c_new; ser = self.series(side, c, init)

    # ---- uniqueness diagnostics ----
    def diagnostics(self):
        z, q, th = self.zeta, self.q, self.theta
        g0 = th if self.A == 0 else mp.mpf(0)        # gamma*(xi->0)
        L0 = -(z + 2*g0)
        Q0 = {'a2': self.nu40-2*z, 'eta': (1-q)*L0+self.nu02+2*g0,
              'kap': (2-q)*L0 - q*z + self.nu21 + 3*g0, 'mu': (2-q)*L0+self.nu21+3*g0,
              'eD': (2-q)*L0 + self.nu40 + 4*g0}
        Q0['b'] = Q0['a2']
        Qinf = {'a2': 2, 'b': 2, 'eta': 1-q, 'kap': 1-q, 'mu': 2-q, 'eD': 2-q}
        Qinf = {k: mp.mpf(v) for k, v in Qinf.items()}
        gs, xs = self.gs, self.xis
        Qs = {'a2': self.nu40-2*z+2*xs, 'eta': self.nu02+2*gs,
              'kap': self.nu21+3*gs-self.lamT, 'mu': self.nu21+3*gs, 'eD': self.nu40+4*gs}
        Qs['b'] = Qs['a2']
        k = {kk: v/self.lamT for kk, v in Qs.items()}
        deps = {'a2': ['a2'], 'b': ['a2', 'b'], 'eta': ['eta'], 'kap': ['a2', 'kap'],
                'mu': ['a2', 'b', 'kap', 'mu'], 'eD': ['a2', 'b', 'eD']}
        okL = {kk: all(Q0[j] > 0 for j in deps[kk]) for kk in deps}
        okR = {kk: all(Qinf[j] > 0 for j in deps[kk]) for kk in deps}
        # at xi_s: values need k_y>0 for y and its inputs, and k_a2>1 for a2' / b
        need = {'a2': k['a2'] > 0, 'b': k['a2'] > 1}
        okS = {'a2': need['a2'], 'b': need['b'], 'eta': k['eta'] > 0,
               'kap': k['a2'] > 1 and k['kap'] > 0,
               'mu': k['a2'] > 1 and k['kap'] > 0 and k['mu'] > 0,
               'eD': k['a2'] > 1 and k['eD'] > 0}
        return dict(Q0=Q0, Qinf=Qinf, k=k, okL=okL, okR=okR, okS=okS)

    def steady(self):
        z, q, xs, gs, th = self.zeta, self.q, self.xis, self.gs, self.theta
        R = self.nu40 - 2*z + 2*xs
        a2 = self.N0 / R
        a2x = 2*a2/(self.lamT - R)                         # (4.17)
        b = -2*(1+q)*xs**(1+self.p)*a2x/R                  # (4.19)
        X = xs*a2x
        eta = 2/(self.d+2)/(self.nu02 + 2*gs)
        kap = self.c*(1 + 2*a2 - (1+q)*X)/(self.nu21 + 3*gs - self.lamT)
        mu = (z*kap + self.c*(a2 - X - th*b/(1+q)))/(self.nu21 + 3*gs)
        eD = -((2*(1+q)+self.d)/(2*self.d)*X + th*b/(2*(1+q)))/(self.nu40 + 4*gs)
        return dict(a2=a2, b=b, eta=eta, kap=kap, mu=mu, eD=eD, X=X)

    def normal(self, xi):
        xi = mp.mpf(xi); dg = self.diagnostics()
        if abs(xi/self.xis - 1) < mp.mpf(10)**(-35):
            v = self.steady(); ok = dg['okS']
        elif xi < self.xis:
            v = self.continue_to('L', xi**(mp.mpf(1)/self.B)); ok = dg['okL']
        else:
            v = self.continue_to('R', xi**(-mp.mpf(1)/self.B)); ok = dg['okR']
        out = {}
        for k in ['a2', 'b', 'eta', 'kap', 'mu', 'eD']:
            out[k] = v[k] if ok[k] else mp.nan
        return out

def table(path='reference_values.csv'):
    sets = [(3, '0.5', '0.5', '0.5'), (2, '0.5', '0.8', '1.0'), (3, '0.5', '0.2', '0.25'),
            (3, '0.0', '0.5', '0.3'), (2, '1.0', '0.5', '0.5')]
    ratios = ['0.05', '0.2', '0.5', '0.9', '1.0', '1.1', '2', '5', '20']
    f20 = lambda v: 'NaN' if mp.isnan(v) else mp.nstr(v, 20, min_fixed=-5, max_fixed=5)
    with open(path, 'w') as fh:
        fh.write('d,q,alpha,theta,xi,xi_s,a2,a2_theta,eta,kappa,mu,eD\n')
        for (d, q, al, th) in sets:
            m = Model(d, q, al, th)
            for r in ratios:
                xi = m.xis*mp.mpf(r)
                v = m.normal(xi)
                row = [str(d), q, al, th, f20(xi), f20(m.xis)] + \
                      [f20(v[k]) for k in ['a2', 'b', 'eta', 'kap', 'mu', 'eD']]
                fh.write(','.join(row) + '\n'); fh.flush()
                print(','.join(row), flush=True)

def main(argv):
    if len(argv) >= 2 and argv[1] == '--table':
        table(); return
    if len(argv) < 6:
        print(__doc__); return
    d, q, al, th = argv[1], argv[2], argv[3], argv[4]
    m = Model(int(d), Fraction(q) if '/' in q else q, al, th)
    xi = m.xis*mp.mpf(argv[6]) if argv[5] == '--ratio' else mp.mpf(argv[5])
    r = m.normal(xi)
    print('d=%s q=%s alpha=%s theta=%s' % (d, q, al, th))
    print('xi_s   =', mp.nstr(m.xis, 25)); print('xi     =', mp.nstr(xi, 25))
    for k, lab in [('a2', 'a2'), ('b', 'da2/dtheta'), ('eta', 'eta*'), ('kap', 'kappa*'),
                   ('mu', 'mu*'), ('eD', 'e_D*')]:
        print('%-10s = %s' % (lab, mp.nstr(r[k], 25)))
    dg = m.diagnostics()
    print('exponents k_y at xi_s:', {k: mp.nstr(v, 8) for k, v in dg['k'].items()})

if __name__ == '__main__':
    main(sys.argv)
