"""What accuracy costs: error against time for every numerical method of imm-ns (``imm-ns accuracy``).

DSMC (IMM, where Eq. (3.13) is exact): |a2 - exact| and the reported standard error against CPU
and wall time, for several N and both time schemes (exact; the naive split scheme as baseline).
DSMC (IHS): standard error against time, and the time needed to resolve DSMC - (b7).
Deterministic methods: the IHS threshold (closed form vs fixed-point iteration), the ODE check of
(4.17), and root finding of a pole, each against a high-precision reference, versus tolerance
and time. Parallel efficiency of a DSMC sweep over 1 and 2 local processes.
Every measurement is made in the run; the fit SE = c / sqrt(collisions) is saved for
``imm-ns simulate --accuracy`` to predict its run time.
"""
from __future__ import annotations

import csv
import io
import json
import math
import time
from pathlib import Path

import numpy as np

from imm_ns.files import atomic_write



def _curve(params, max_samples, every):
    """Error and cost of one a2 run, recorded every ``every`` samples (the measurement stepped directly)."""
    from imm_ns.dsmc.estimate import estimate
    from imm_ns.dsmc.measurements import A2
    sim = A2(params)
    sim.start()
    sim.warmup()
    rows = []
    cpu0, wall0 = time.process_time(), time.perf_counter()
    m = every
    while m <= max_samples:
        while len(sim.a2s) < m:
            sim.step()
        est = estimate(sim.a2s, sim.Ts)
        if np.isfinite(est["a2_err"]):
            rows.append({"samples": len(sim.a2s), "collisions": sim.collisions, "cpu_s": time.process_time() - cpu0,
                         "wall_s": time.perf_counter() - wall0, "a2": est["a2"], "a2_err": est["a2_err"],
                         "abs_err": abs(est["a2"] - sim.a2_theory), "a2_theory": sim.a2_theory})
        m += every
    return rows


def dsmc_study(quick):
    from imm_ns.dsmc.params import SimParams
    runs = []
    alphas = (0.5,) if quick else (0.2, 0.5, 0.8)
    for a in alphas:
        sizes = ((5_000, 1400, 100),) if quick else ((10_000, 3000, 100), (100_000, 1500, 100))
        if a == 0.5 and not quick:
            sizes += ((1_000_000, 1100, 50),)             # the large-N end: 10^9 collisions, about a minute
        for n, samples, every in sizes:
            runs.append(("imm", "exact", n, a, _curve(SimParams("imm", 3, a, 0.62, 0.5, 0.5, n, seed=7), samples, every)))
        n, samples = (5_000, 1300) if quick else (10_000, 1500)
        runs.append(("imm", "split dt=0.1", n, a,
                     _curve(SimParams("imm", 3, a, 0.62, 0.5, 0.5, n, seed=7, scheme="split", dt=0.1), samples,
                            100)))
        if not quick:
            runs.append(("ihs", "exact", 100_000, a, _curve(SimParams("ihs", 3, a, 0.62, 0.5, 0.5, 100_000, seed=8),
                                                            1500, 100)))
    if not quick:
        runs.append(("ihs", "exact", 10_000, 0.5, _curve(SimParams("ihs", 3, 0.5, 0.62, 0.5, 0.5, 10_000, seed=9),
                                                         3000, 200)))

    return runs


def transport_study(quick):
    """DSMC transport coefficients (IMM d = 3, alpha = 1/2, xi*_s = 1, beta = q = 1/2, where (5.14)-(5.16) are
    exact): error against wall time. eta*: the shear-flow runs to an absolute target (dsmc/measurements/shear.py);
    kappa*, mu*, e_D*: one heat-flux run of R replicas (dsmc/measurements/heat.py), its estimator applied to
    the first 2, 4, 8, ... replicas, each with the wall time those replicas took. Every run is new (a
    temporary store): the times are this machine's."""
    import tempfile

    from imm_ns.dsmc import driver
    from imm_ns.dsmc.measurements import Eta, Heat
    from imm_ns.dsmc.measurements.heat_theory import theory_values
    from imm_ns.dsmc.measurements.shear import eta_theory
    from imm_ns.dsmc.params import SimParams
    rows = []
    p = SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=10_000, seed=17)
    th = eta_theory(p)
    for rel in ((0.004,) if quick else (0.004, 0.002, 0.001)):
        with tempfile.TemporaryDirectory() as tmp:
            e = driver.run(Eta(p, {"accuracy": rel * th}), tmp).entry
        rows.append(("eta", f"target {rel:g}", e["wall_s"], e["values"]["eta"]["value"], e["values"]["eta"]["error"], th))
    n, R = (20_000, 4) if quick else (100_000, 32)
    hp = SimParams("imm", 3, 0.5, 1.0, 0.5, 0.5, particles=n, seed=17)
    h = Heat(hp, {"replicas": max(R, 16)})
    h.start()
    h.warmup()
    while len(h.PA) < R:
        h.step()
    kth, mth, eth = theory_values(hp)
    k = 2
    while k <= R:
        (kap, mu, eD), err, _ = h.estimate(k)
        wall = sum(h.walls[:k])
        rows.append(("kappa", f"{k} replicas of N = {n}", wall, kap, float(err[0]), kth))
        rows.append(("mu", f"{k} replicas of N = {n}", wall, mu, float(err[1]), mth))
        rows.append(("eD", f"{k} replicas of N = {n}", wall, eD, float(err[2]), eth))
        k *= 2
    return rows


def transport_table(rows):
    lines = ["| coefficient | run | wall (s) | value | error (1 sigma) | exact | abs. error |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {q} | {v} | {w:.1f} | {x:.5f} | {e:.1e} ({100 * e / abs(x):.1f} %) | {t:.5f} | {abs(x - t):.1e} |"
              for q, v, w, x, e, t in rows]
    return "\n".join(lines)


def numerics_study(quick=False):
    """Deterministic methods: error vs tolerance and time against a 50-digit reference."""
    import mpmath as mp
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    from imm_ns.models import ihs, imm
    mp.mp.dps = 50
    rows = []
    # 1. IHS threshold: closed form vs fixed-point iteration a <- (b7)(xi = zeta(a)), alpha grid of 201
    alpha = np.linspace(0, 1, 201)
    ref = []
    for a in alpha:
        am = mp.mpf(a)
        f = lambda x, am=am: x - 16 * (1 - am) * (1 - 2 * am**2) / (  # noqa: E731
            9 + 24 * 3 - am * (41 - 24) + 30 * (1 - am) * am**2 + 64 * 15 / (1 + am) * (1 - am**2) / 6 * (1 + 3 * x / 16))
        ref.append(float(mp.findroot(f, mp.mpf(0))))
    ref = np.array(ref)
    t0 = time.perf_counter()
    for _ in range(20):
        closed = ihs.kurtosis_threshold(alpha, 3)
    rows.append(("IHS threshold (b6)+(b7)", "closed form", 0.0, float(np.max(np.abs(closed - ref))),
                 (time.perf_counter() - t0) / 20))
    for tol in (1e-4, 1e-6, 1e-8, 1e-10, 1e-12, 1e-14):
        t0 = time.perf_counter()
        for _ in range(20):
            x = np.zeros_like(alpha)
            for _it in range(200):
                new = ihs.kurtosis_steady(alpha, 3, ihs.cooling_rate(alpha, 3, x))
                if np.max(np.abs(new - x)) <= tol:
                    x = new
                    break
                x = new
        rows.append(("IHS threshold (b6)+(b7)", "fixed-point iteration", tol, float(np.max(np.abs(x - ref))),
                     (time.perf_counter() - t0) / 20))
    # 2. the ODE check of (4.17): slope of the integrated (4.16) vs the exact l'Hopital value
    a, d, q, xi = 0.5, 3, 0.5, 1.0
    theta = float(imm.theta_steady(a, d, q, xi))
    exact = float(imm.kurtosis_xi_derivative(a, d, q, xi))
    a2s = float(imm.kurtosis_steady(a, d, xi))

    def rhs(x, y):
        return [float(imm.kurtosis_rate(y[0], a, d, q, x, theta * x ** (-1 / (1 + q))))]
    for rtol in (1e-4, 1e-6, 1e-8, 1e-10, 1e-12):
        t0 = time.perf_counter()
        hs = np.array([2e-5, 1e-5]) * xi
        sl = [(solve_ivp(rhs, (2 * xi, xi + h), [0.0], method="Radau", rtol=rtol, atol=rtol * 1e-3).y[0, -1] - a2s) / h
              for h in hs]
        est = 2 * sl[1] - sl[0]
        rows.append(("ODE check of (4.17)", "Radau + Richardson", rtol, abs(est - exact) / abs(exact),
                     time.perf_counter() - t0))
    # 3. root finding of the (5.12) pole against its closed form (4-d)/3d
    f = lambda x: float(imm.nu_2_1(x, 2) - 2 * imm.cooling_rate(x, 2))  # noqa: E731
    for xtol in (1e-4, 1e-8, 1e-12, 1e-15):
        t0 = time.perf_counter()
        for _ in range(50):
            r = brentq(f, 0.0, 1.0, xtol=xtol)
        rows.append(("pole of (5.12), d = 2", "brentq", xtol, abs(r - 1 / 3), (time.perf_counter() - t0) / 50))
    # 4. the unsteady normal solution against mpmath.odefun (20 digits; about a minute, so not in --quick)
    if not quick:
        from imm_ns.unsteady.local import accuracy_points
        rows += [("unsteady IMM (4.16), (5.4)-(5.10), 12 xi*", "Chebyshev collocation", tol, err, sec)
                 for tol, err, sec in accuracy_points()]
    return rows


def parallel_study(quick):
    """Wall time of a sweep of 4 a2 points (the minimum run of 1100 samples each) on 1 and 2 processes."""
    import tempfile

    from imm_ns.dsmc.measurements import A2
    from imm_ns.dsmc.params import SimParams
    from imm_ns.dsmc.sweep import run_points
    n = 5000 if quick else 50_000
    pts = [A2(SimParams("imm", 3, a, 0.62, 0.5, 0.5, n, seed=31), {"samples": 1100}) for a in (0.2, 0.4, 0.6, 0.8)]
    out = []
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run_points(pts, folder=tmp, workers=workers)
            out.append((workers, time.perf_counter() - t0))
    return out


def fit(runs):
    """SE = c / sqrt(collisions) per (model, scheme, N) and the seconds per collision, from the curves."""
    out = {}
    for model, scheme, n, a, rows in runs:
        if scheme != "exact" or len(rows) < 3:
            continue
        c = np.median([r["a2_err"] * math.sqrt(r["collisions"]) for r in rows[len(rows) // 2:]])
        spc = rows[-1]["wall_s"] / rows[-1]["collisions"]
        out.setdefault(f"{model},{n}", []).append((float(c), float(spc)))
    return {k: {"c": float(np.median([x[0] for x in v])), "s_per_collision": float(np.median([x[1] for x in v]))}
            for k, v in out.items()}


from imm_ns.dsmc.forecast import FIT_FILE, predict, seconds_per_collision  # noqa: E402,F401 (used by simulate)


OUTPUTS = ("accuracy_dsmc.csv", "accuracy_dsmc.png", "accuracy_numerics.csv", "accuracy_numerics.png",
           "accuracy_parallel.csv", "accuracy_fit.json", "accuracy_transport.csv")


def write_outputs(out, runs, num, par, fits):
    out = Path(out)
    lines = ["model,scheme,particles,alpha,samples,collisions,cpu_s,wall_s,a2,a2_err,abs_err,a2_theory"]
    for model, scheme, n, a, rows in runs:
        for r in rows:
            lines.append(f"{model},{scheme},{n},{float(a)!r}," + ",".join(repr(float(r[k])) if k not in (
                "samples", "collisions") else str(int(r[k])) for k in
                ("samples", "collisions", "cpu_s", "wall_s", "a2", "a2_err", "abs_err", "a2_theory")))
    atomic_write(out / "accuracy_dsmc.csv", "\n".join(lines) + "\n")
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")          # method names contain commas: quoted
    w.writerow(["method", "variant", "tolerance", "error", "seconds"])
    w.writerows([m, v, repr(float(t)), repr(float(e)), repr(float(s))] for m, v, t, e, s in num)
    atomic_write(out / "accuracy_numerics.csv", buf.getvalue())
    atomic_write(out / "accuracy_parallel.csv", "workers,wall_s\n" + "".join(f"{w},{float(t)!r}\n" for w, t in par))
    _plot_dsmc(out, runs)
    _plot_numerics(out, num)


def read_outputs(out):
    """(runs, num) back from accuracy_dsmc.csv and accuracy_numerics.csv: the plots need nothing else."""
    out = Path(out)
    groups = {}
    with open(out / "accuracy_dsmc.csv", newline="") as f:
        for r in csv.DictReader(f):
            key = (r["model"], r["scheme"], int(r["particles"]), float(r["alpha"]))
            groups.setdefault(key, []).append({k: (int(r[k]) if k in ("samples", "collisions") else float(r[k]))
                                               for k in ("samples", "collisions", "cpu_s", "wall_s", "a2", "a2_err",
                                                         "abs_err", "a2_theory")})
    with open(out / "accuracy_numerics.csv", newline="") as f:
        num = [(r["method"], r["variant"], float(r["tolerance"]), float(r["error"]), float(r["seconds"]))
               for r in csv.DictReader(f)]
    return [(*k, rows) for k, rows in groups.items()], num


def replot(out="figures"):
    """Redraw accuracy_dsmc.png and accuracy_numerics.png from their CSVs (no measurement)."""
    runs, num = read_outputs(out)
    _plot_dsmc(Path(out), runs)
    _plot_numerics(Path(out), num)
    return f"redrew {Path(out) / 'accuracy_dsmc.png'}, {Path(out) / 'accuracy_numerics.png'} from their CSVs\n"


def _n_tex(n):
    e = int(round(math.log10(n)))
    return rf"10^{{{e}}}" if n == 10**e else f"{n:g}"


# one colour per (model, scheme, N), IHS dashed: no two close hues (red and brown were confused)
_STYLE = {("imm", "exact", 10_000): ("C0", "-"), ("imm", "exact", 100_000): ("C1", "-"),
          ("imm", "exact", 1_000_000): ("C4", "-"), ("imm", "split dt=0.1", 10_000): ("C2", "-"),
          ("ihs", "exact", 10_000): ("k", "--"), ("ihs", "exact", 100_000): ("C3", "--")}


def _plot_dsmc(out, runs):
    """Error of a2 against CPU time (top row) and wall time (bottom row), one column per alpha; the
    runs are single-process, so the two agree to within the machine's noise (their ratio is printed)."""
    fig = _dsmc_figure(runs)
    fig.savefig(out / "accuracy_dsmc.png", dpi=150)


def _dsmc_figure(runs):
    from matplotlib import rc_context
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from matplotlib.ticker import NullFormatter

    from imm_ns.figures.style import RC
    alphas = sorted({a for m, _, _, a, _ in runs})
    clocks = (("cpu_s", "CPU time (s)"), ("wall_s", "wall time (s)"))
    with rc_context(RC):
        fig = Figure(figsize=(3.3 * len(alphas), 6.8), layout="constrained")
        FigureCanvasAgg(fig)
        grid = fig.subplots(2, len(alphas), squeeze=False)
        for row, (clock, xlabel) in enumerate(clocks):
            axes = grid[row]
            extra = iter(f"C{k}" for k in range(5, 10))
            for model, scheme, n, a, rows in runs:
                if not rows:
                    continue
                ax = axes[alphas.index(a)]
                color, ls = _STYLE.get((model, scheme, n)) or (next(extra), "-")
                what = rf"{model.upper()}, $N={_n_tex(n)}$" + (
                    rf", split $\Delta t={scheme.partition('=')[2]}/\nu_\mathrm{{s}}$" if scheme.startswith("split")
                    else "")
                t = np.array([r[clock] for r in rows])
                ax.loglog(t, [r["a2_err"] for r in rows], ls, color=color, label=what + ": std. error")
                if model == "imm":
                    ae = np.array([max(r["abs_err"], 1e-7) for r in rows])
                    ax.loglog(t, ae, "o", ms=3, mfc="none", color=color,
                              label=what + r": $|a_2 - a_2^{(3.13)}|$")
            for col, a in enumerate(alphas):
                ax = axes[col]
                first = next((rows for m, sc, n, aa, rows in runs if m == "imm" and sc == "exact" and aa == a
                              and rows), None)
                if first:      # the statistical law, anchored at the first IMM point
                    t0, e0 = first[0][clock], first[0]["a2_err"]
                    ts = np.geomspace(t0, ax.get_xlim()[1], 10)
                    ax.loglog(ts, e0 * np.sqrt(t0 / ts), "k:", lw=0.8, label=r"$\propto t^{-1/2}$")
                ax.set_xlabel(xlabel)
                ax.xaxis.set_minor_formatter(NullFormatter())     # less than a decade: minor labels overlap
                if col == 0:
                    ax.set_ylabel(r"error of $a_{2,\mathrm{s}}$")
                ax.set_title(rf"$\alpha={a}$, $d=3$, $\xi^*_\mathrm{{s}}=0.62$: against {xlabel[:-4]}", fontsize=9)
        ratio = np.array([r["wall_s"] / r["cpu_s"] for *_, rows in runs for r in rows if r["cpu_s"] > 0])
        if ratio.size:
            fig.suptitle(f"one process per run: wall time / CPU time = {ratio.min():.2f} to {ratio.max():.2f}",
                         fontsize=9)
        seen = {}
        for ax in grid[0]:
            for h, lab in zip(*ax.get_legend_handles_labels()):
                seen.setdefault(lab, h)
        fig.legend(list(seen.values()), list(seen), loc="outside lower center", ncol=min(3, max(1, len(alphas))),
                   fontsize=7)
    return fig


def _plot_numerics(out, num):
    fig = _numerics_figure(num)
    fig.savefig(out / "accuracy_numerics.png", dpi=150)


def _numerics_figure(num):
    """Error against tolerance (left) and time (right), one y axis for both (labelled once, short: the
    long label was clipped, repeated over the left panel and ran into the legend)."""
    from matplotlib import rc_context
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from imm_ns.figures.style import RC
    with rc_context(RC):
        fig = Figure(figsize=(7.0, 4.0), layout="constrained")
        FigureCanvasAgg(fig)
        ax1, ax2 = fig.subplots(1, 2, sharey=True)
        groups = {}
        for m, v, t, e, s in num:
            groups.setdefault((m, v), []).append((t, max(e, 1e-18), s))
        for k, ((m, v), pts) in enumerate(groups.items()):
            t, e, s = map(np.array, zip(*pts))
            lab = f"{m}: {v}"
            if np.all(t > 0):
                ax1.loglog(t, e, "o-", color=f"C{k}", label=lab)
            else:
                ax1.axhline(e[0], color=f"C{k}", ls="--", label=lab + " (no tolerance)")
            ax2.loglog(s, e, "o-" if len(s) > 1 else "s", color=f"C{k}")
        ax1.set_xlabel("tolerance")
        ax1.set_ylabel("error")
        ax2.set_xlabel("time per evaluation (s)")
        ax2.tick_params(labelleft=False)
        fig.suptitle("error against a high-precision (mpmath) reference", fontsize=10)
        fig.legend(*ax1.get_legend_handles_labels(), loc="outside lower center", ncol=2, fontsize=7)
    return fig


def cost_table(runs, fits):
    """README table: time to reach a target standard error at alpha = 0.5 (measured or extrapolated)."""
    lines = ["| target std. error of a2 (alpha = 0.5, d = 3, xi* = 0.62) | model | N | scheme | time | how |",
             "|---|---|---|---|---|---|"]
    for model in ("imm", "ihs"):
        for target in (1e-3, 1e-4, 1e-5):
            best = None
            for m, scheme, n, a, rows in runs:
                if m != model or scheme != "exact" or a != 0.5:
                    continue
                hit = next((r for r in rows if r["a2_err"] <= target), None)
                if hit is not None:
                    cand = (hit["wall_s"], n, "measured")
                else:
                    k = f"{model},{n}"
                    if k not in fits:
                        continue
                    coll = (fits[k]["c"] / target) ** 2
                    cand = (coll * fits[k]["s_per_collision"], n, "extrapolated from SE = c/sqrt(collisions); "
                            "the O(1/N) finite-N bias is not resolved at this level")
                if best is None or cand[0] < best[0]:
                    best = cand
            if best:
                lines.append(f"| {target:.0e} | {model.upper()} | {best[1]:.0e} | exact | {best[0]:.3g} s | {best[2]} |")
    return "\n".join(lines) + "\n"


def ihs_resolution(fits, cache=None):
    """Per alpha of Fig. 1: DSMC - (b7) for IHS and the time to resolve it at 2 sigma,
    t = max((2c/|D|)^2, minimum run) x s/collision."""
    from imm_ns.errors import InputError
    from imm_ns.figures.kinds import evaluate
    from imm_ns.figures.kinds import load_builtin
    try:
        cols, _ = evaluate(load_builtin("fig1"), sim="cache", cache=cache)
    except InputError:
        return "(Fig. 1's DSMC results are not in the cache: run imm-ns plot fig1)\n"
    lines = ["| alpha | IHS DSMC - (b7) | +- | time to resolve at 2 sigma (N = 1e5, from SE = c/sqrt(collisions), "
             "at least the 1000-sample minimum run) |",
             "|---|---|---|---|"]
    a, y, e, th = cols["alpha"], cols["a2_dsmc_ihs_d3"], cols["a2_dsmc_ihs_d3_err"], cols["a2_ihs_d3"]
    for k in np.flatnonzero(np.isfinite(y)):
        dd = y[k] - th[k]
        guess = predict("ihs", 100_000, abs(dd) / 2, fits) if dd else None     # 2 sigma = |D|
        t = guess[1] if guess else float("inf")
        note = " (resolved by Fig. 1's run)" if abs(dd) > 2 * e[k] else " (not resolved by Fig. 1's run)"
        lines.append(f"| {a[k]:g} | {dd:+.2e} | {e[k]:.1e} | {t:.3g} s{note} |")
    return "\n".join(lines) + "\n"


def run_study(out="figures", quick=False):
    runs = dsmc_study(quick)
    num = numerics_study(quick)
    par = parallel_study(quick)
    trans = transport_study(quick)
    fits = fit(runs)
    write_outputs(out, runs, num, par, fits)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["coefficient", "run", "wall_s", "value", "error", "exact"])
    w.writerows([q, v, repr(float(t)), repr(float(x)), repr(float(e)), repr(float(th))] for q, v, t, x, e, th in trans)
    atomic_write(Path(out) / "accuracy_transport.csv", buf.getvalue())
    # the fit measured here; the one `simulate --accuracy` uses ships with the package (FIT_FILE): copy
    # OUT/accuracy_fit.json over src/imm_ns/data/accuracy_fit.json to adopt it (never written from here)
    atomic_write(Path(out) / "accuracy_fit.json", json.dumps(fits, indent=1, sort_keys=True) + "\n")
    text = [cost_table(runs, fits), ihs_resolution(fits if not quick else json.loads(FIT_FILE.read_text())
                                                   if FIT_FILE.is_file() else fits),
            "| method | variant | tolerance | error | time (s) |", "|---|---|---|---|---|"]
    text += [f"| {m} | {v} | {t:g} | {e:.2e} | {s:.2e} |" for m, v, t, e, s in num]
    t1 = dict(par)[1]
    t2 = dict(par)[2]
    text += ["", f"parallel sweep of 4 DSMC points: 1 process {t1:.1f} s, 2 processes {t2:.1f} s, "
             f"speed-up {t1 / t2:.2f}, efficiency {t1 / (2 * t2):.0%}", "", transport_table(trans)]
    return "\n".join(text) + "\n"
