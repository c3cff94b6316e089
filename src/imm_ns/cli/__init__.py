"""The ``imm-ns`` command line: plot, list, table, simulate, check, errata, claims, accuracy.

Heavy modules (matplotlib, yaml, numba) are imported inside the command that needs them, so
``imm-ns table`` starts without matplotlib. One module per group of commands; :mod:`.common` holds the
group and the one-line error handling.
"""
from imm_ns.cli import plot, simulate, studies, table  # noqa: F401 (they register their commands)
from imm_ns.cli.common import main

__all__ = ["main"]

if __name__ == "__main__":
    main()
