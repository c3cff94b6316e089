"""Each intermediate of imm.py / ihs.py is evaluated once per coefficients() call (issue 9, item 12).

The speed itself is measured by ``benchmarks/run.py`` (ratios to a baseline of the same run), never
asserted here; what is asserted is the cause of the old slowness: (b7), (b6), (3.9.1), (b8), ...
recomputed by every quantity that needs them. Every function defined in the two modules is wrapped
by a counter for the duration of one call.
"""
import collections
import inspect
import itertools
import warnings

import numpy as np
import pytest

from imm_ns.models import ihs, imm
from imm_ns.models.imm import steady as imm_steady, transport as imm_transport
from imm_ns.models.numerics import PoleWarning
from imm_ns.models.transport import coefficients

VARIANTS = {"imm": ("derived", "printed", "E1", "E2"), "ihs": ("derived", "printed", "E3", "E4")}


def _count_calls(monkeypatch, modules):
    """Wrap every function of alpha defined in ``modules`` by a counter, in every one of their namespaces
    (imm.transport calls the functions it imported from imm.steady by their names there)."""
    calls = collections.Counter()
    names = {m.__name__ for m in modules}
    wrapped = {}
    for module in modules:
        for name, f in list(vars(module).items()):
            if (callable(f) and getattr(f, "__module__", None) in names
                    and next(iter(inspect.signature(f).parameters), None) == "alpha"):   # functions of alpha
                if id(f) not in wrapped:
                    def wrapper(*args, _f=f, _name=f.__name__, **kwargs):
                        calls[_name] += 1
                        return _f(*args, **kwargs)
                    wrapped[id(f)] = wrapper
                monkeypatch.setattr(module, name, wrapped[id(f)])
    return calls


@pytest.mark.parametrize("model,variant,xi", [(m, v, x) for m in ("imm", "ihs") for v, x in
                                              itertools.product(VARIANTS[m], (1.0, "threshold"))])
def test_each_intermediate_evaluated_once(monkeypatch, model, variant, xi):
    modules = (imm_steady, imm_transport) if model == "imm" else (ihs,)   # imm: a package of two modules
    alpha = np.linspace(0, 1, 11)
    beta = 0.0 if xi == "threshold" else 0.5
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PoleWarning)
        want = coefficients(model, alpha, d=3, q=0.5, beta=beta, xi=xi, variant=variant)
        with monkeypatch.context() as m:
            calls = _count_calls(m, modules)
            got = coefficients(model, alpha, d=3, q=0.5, beta=beta, xi=xi, variant=variant)
    allowed = collections.Counter()
    if model == "ihs" and xi == "threshold":
        # (b6) twice, with different arguments: once for xi*_s = zeta*_s itself (a2 of the
        # quadratic, ihs.threshold_noise), once for zeta*_s from (b7) at that xi*_s
        allowed["cooling_rate"] = 2
    repeated = {name: n for name, n in calls.items() if n > max(1, allowed[name])}
    assert not repeated, f"evaluated more than once per call: {repeated}"
    assert calls, "no call was counted (wrapping failed)"
    for key in want:                                 # wrapping changes nothing
        np.testing.assert_array_equal(got[key], want[key], err_msg=key)
