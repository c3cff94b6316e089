"""The ``imm-ns`` console script: a Ctrl-C from the first instant (while the command line is still being
imported) ends quietly with exit status 130, never a traceback."""
import signal
import sys


def _quiet(signum, frame):
    sys.stderr.write("imm-ns: interrupted\n")
    sys.exit(130)


def main():
    signal.signal(signal.SIGINT, _quiet)
    try:
        from imm_ns.cli import main as cli_main
    except KeyboardInterrupt:
        _quiet(signal.SIGINT, None)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    return cli_main()
