"""Long DSMC runs (not a test): IMM against the exact (3.13), per point within 2 sigma, and IHS against (b7).

IMM at alpha in {0.2, 0.5, 0.8}, d in {2, 3}, xi*_s in {0.62, 1}; N = 10^5, target error 1e-4.
Results go to the DSMC cache (per-user, or $IMM_NS_CACHE) and figures/dsmc_validation.csv; prints a markdown table.
Run: python benchmarks/dsmc_validation.py [--workers 2]
"""
import sys

from imm_ns.dsmc.measurements import A2
from imm_ns.dsmc.params import SimParams
from imm_ns.dsmc.sweep import run_points
from imm_ns.files import atomic_write


def main():
    workers = int(sys.argv[sys.argv.index("--workers") + 1]) if "--workers" in sys.argv else None
    pts = [SimParams("imm", d, a, xi, 0.5, 0.5, particles=100_000, seed=1000 + k)
           for k, (a, d, xi) in enumerate((a, d, xi) for a in (0.2, 0.5, 0.8) for d in (2, 3) for xi in (0.62, 1.0))]
    pts += [SimParams("ihs", 3, a, 0.62, 0.5, 0.5, particles=100_000, seed=2000 + k) for k, a in enumerate((0.2, 0.5, 0.8))]
    outs = run_points([A2(p, {"accuracy": 1e-4}) for p in pts], workers=workers, report=lambda l: print(l, file=sys.stderr))
    res = [{**o.entry, "a2": o.entry["values"]["a2"]["value"], "a2_err": o.entry["values"]["a2"]["error"],
            "a2_theory": o.entry["values"]["a2"]["theory"]} for o in outs]
    print("| model | d | alpha | xi*_s | a2 (DSMC) | theory | (DSMC - theory)/sigma | within 2 sigma | N | collisions | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    lines = ["model,d,alpha,xi,a2,a2_err,a2_theory,z,collisions,wall_s"]
    for p, r in zip(pts, res):
        z = (r["a2"] - r["a2_theory"]) / r["a2_err"]
        print(f"| {p.model.upper()} | {p.d} | {p.alpha} | {p.xi} | {r['a2']:.5f} +- {r['a2_err']:.1e} | "
              f"{r['a2_theory']:.5f} ({'3.13' if p.model == 'imm' else 'b7'}) | {z:+.2f} | {abs(z) <= 2} | "
              f"{p.particles} | {r['collisions']:.2e} | {r['wall_s']:.0f} |")
        lines.append(f"{p.model},{p.d},{p.alpha!r},{p.xi!r},{r['a2']!r},{r['a2_err']!r},{r['a2_theory']!r},{z!r},"
                     f"{r['collisions']},{r['wall_s']!r}")
    atomic_write("figures/dsmc_validation.csv", "\n".join(lines) + "\n")


if __name__ == "__main__":
    from imm_ns.errors import SweepInterrupted
    try:
        main()
    except SweepInterrupted as exc:          # Ctrl-C: every checkpoint kept, the same command resumes
        print(f"dsmc_validation: {exc}", file=sys.stderr)
        sys.exit(130)
