"""Results keep their values through refactors: one shear run, one heat-flux replica and one transient
run, recorded (tests/data/run_fingerprints.json) with the code of commit 9688dfc, before the run driver
existed, like the a2 hashes of test_dsmc_shear.py (the steady sample of a replica is the old
``steady_samples(p, 1, seed)``, now ``steady_base``). Shear and transient runs are compiled-kernel runs and
are compared bit for bit (SHA-256); the heat replica passes through NumPy and SciPy arithmetic as well,
and since the running-sum measurement (docs/dsmc_heatflux.md section 6) its heat flux is summed in another
order than the recorded pass over N: the same collisions exactly, the series to 1e-8 of their largest value
(measured: 1e-9 for IMM, 3e-12 for IHS; a changed collision or stream changes the collision count)."""
import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from imm_ns.dsmc.measurements import heat_states as hf
from imm_ns.dsmc.measurements.shear import ShearSeries
from imm_ns.dsmc.measurements.transient import transient_run
from imm_ns.dsmc.params import SimParams

FP = json.loads((Path(__file__).parent / "data" / "run_fingerprints.json").read_text())


@pytest.mark.parametrize("model", ["imm", "ihs"])
def test_shear_run_unchanged(model):
    r = ShearSeries(SimParams(model, 3, 0.5, 1.0, 0.5, 0.5, particles=2000, seed=7), 0.15, 7)
    for _ in range(30):
        r.chunk()
    h = hashlib.sha256(r.gas.s.tobytes() + np.array(r.Ts).tobytes() + np.array(r.Pxy).tobytes()
                       + np.array(r.Pxx).tobytes() + np.array(r.Pyy).tobytes() + r.gas.st.tobytes()).hexdigest()
    assert h == FP["shear"][model]


@pytest.mark.parametrize("model,d", [("imm", 3), ("ihs", 2)])
def test_heat_replica_unchanged(model, d):
    p = SimParams(model, d, 0.5, 1.0, 0.5, 0.5, particles=3000, seed=7)
    base, _ = hf.steady_base(p, 7)
    want = FP["heat"][model]
    assert float(np.sum(base ** 2)) == pytest.approx(want["base_sum"], rel=1e-12)
    t, PA, PB, coll, PD = hf.replica(p, base, 1234)
    assert coll == want["collisions"]
    for got, key in ((t, "t"), (PA, "PA"), (PB, "PB"), (PD, "PD")):
        np.testing.assert_allclose(got, want[key], rtol=1e-8, atol=1e-8 * float(np.max(np.abs(want[key]))))


def test_transient_run_unchanged():
    t, T, a2, _ = transient_run(3, 0.5, 0.5, 1.0, 0.05, particles=2000, seed=7, t_end=1.0)
    assert hashlib.sha256(t.tobytes() + T.tobytes() + a2.tobytes()).hexdigest() == FP["transient"]["imm"]
