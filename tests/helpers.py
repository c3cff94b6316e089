"""Small helpers for the DSMC tests: step a measurement in memory (no store) and flatten an a2 result."""
from imm_ns.dsmc.measurements import A2


def measure(m):
    """Run ``m`` in memory (``driver.measure``) and return the measurement itself."""
    from imm_ns.dsmc.driver import measure as run
    run(m)
    return m


def flat(entry):
    """An a2 entry with its values flattened: a2, a2_err, a2_theory, T, T_err next to the other fields."""
    v = entry["values"]
    return {**entry, "a2": v["a2"]["value"], "a2_err": v["a2"]["error"], "a2_theory": v["a2"]["theory"],
            "T": v["T"]["value"], "T_err": v["T"]["error"]}


def a2_run(params, samples=1100, accuracy=None):
    """One a2 run to ``samples`` (or ``accuracy``), its result flattened."""
    m = measure(A2(params, {"accuracy": accuracy} if accuracy is not None else {"samples": samples}))
    return flat(m.result())
