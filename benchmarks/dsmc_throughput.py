"""DSMC throughput (not a test): collisions per second per core vs the floor of drawing the same random
numbers alone, in the same run. Run: python benchmarks/dsmc_throughput.py [--quick]"""
import time

from imm_ns.dsmc.measurements import A2
from imm_ns.dsmc.params import SimParams


def rng_floor(sim, chunks, accepted):
    """Time to draw exactly the random numbers of `chunks` chunks of `sim` (same generator, nothing else)."""
    from imm_ns.dsmc import kernel
    from imm_ns.dsmc.rng import seed_state
    p, n, d = sim.params, sim.params.particles, sim.params.d
    k = n if p.model == "imm" else max(1, int(n / sim.gas.p_acc))
    st = seed_state(123, 8)
    kernel.random_floor(st, kernel.dims(d), 10, 10, n, sim.xi2 > 0, p.model == "ihs")
    t0 = time.perf_counter()
    for _ in range(chunks):
        kernel.random_floor(st, kernel.dims(d), k, accepted // chunks, n, sim.xi2 > 0, p.model == "ihs")
    return time.perf_counter() - t0


def main():
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N = 10^5 only (about 10 s)")
    quick = ap.parse_args().quick
    sizes = (10**5,) if quick else (10**5, 10**6)
    print("| model | N | collisions/s | accepted fraction | random numbers alone, per collision | ratio to floor |")
    print("|---|---|---|---|---|---|")
    for model in ("imm", "ihs"):
        for n in sizes:
            sim = A2(SimParams(model, 3, 0.5, 0.62, 0.5, particles=n, seed=1))
            sim.start()
            sim.warmup()
            for _ in range(3):                          # warm up + settle p_acc
                sim.step()
            c0, chunks = sim.collisions, 6 if n >= 10**6 else 30
            t0 = time.perf_counter()
            for _ in range(chunks):
                sim.step()
            el = time.perf_counter() - t0
            coll = sim.collisions - c0
            floor = rng_floor(sim, chunks, coll)
            print(f"| {model.upper()} | {n:.0e} | {coll / el:.3g} | {coll / (chunks * (n if model == 'imm' else int(n / sim.gas.p_acc))):.2f} "
                  f"| {coll / floor:.3g} /s | {el / floor:.2f} |")


if __name__ == "__main__":
    main()
