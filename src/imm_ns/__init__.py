"""imm-ns: Navier-Stokes transport coefficients of driven inelastic Maxwell models
(IMM) and inelastic hard spheres (IHS), after Chamorro, Garzó & Vega Reyes.

``from imm_ns import imm, ihs`` gives one function per equation of the paper;
:func:`imm_ns.models.transport.coefficients` gives every steady-state quantity of a
model at once; ``from imm_ns import unsteady`` the unsteady normal solution.

Layout, in the order data flows: ``models`` (the equations) -> ``unsteady`` (their time-dependent
states) -> ``dsmc`` (the simulator: one event loop, one driver, measurement plug-ins, the store)
-> ``figures`` (config -> scene -> columns -> CSV -> PNG; tables) -> ``studies`` (claims, accuracy,
errata impact, golden check) -> ``cli``. Imports go one way only, down this list.
"""
__version__ = "0.1.0"

_LAZY = {"imm": "imm_ns.models.imm", "ihs": "imm_ns.models.ihs", "unsteady": "imm_ns.unsteady"}


def __getattr__(name):          # PEP 562: the models load on first use, so the command line starts fast
    import importlib
    if name in _LAZY:
        return importlib.import_module(_LAZY[name])
    if name == "coefficients":
        from imm_ns.models.transport import coefficients
        return coefficients
    raise AttributeError(f"module 'imm_ns' has no attribute {name!r}")


__all__ = ["imm", "ihs", "unsteady", "coefficients", "__version__"]
