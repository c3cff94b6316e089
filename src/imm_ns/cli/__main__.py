"""``python -m imm_ns.cli``: the same as the ``imm-ns`` command."""
from imm_ns.cli import main

main()
