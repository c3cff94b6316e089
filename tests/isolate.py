"""Run the command line in a forked child with a memory bound (RLIMIT_AS) and a time bound.

A fork shares the already imported numpy and matplotlib, so a case costs what the command costs
(tenths of a second), not a fresh interpreter (1-2 s). The child runs ``imm-ns`` through click's
CliRunner and sends back the exit code, stdout, stderr and the exception (type and traceback) that
ended it; the parent kills it when the time bound passes.
"""
import json
import os
import resource
import select
import signal
import sys
import time
import traceback

MEMORY = 1 << 30          # address space a case may add to what the test process already maps
TIMEOUT = 20.0            # seconds per case (the largest legal config takes about 4 s here)


class Outcome:
    def __init__(self, exit_code, stdout, stderr, exception, trace, seconds, timed_out=False):
        self.exit_code, self.stdout, self.stderr = exit_code, stdout, stderr
        self.exception, self.trace, self.seconds, self.timed_out = exception, trace, seconds, timed_out

    def __repr__(self):
        return (f"Outcome(exit {self.exit_code}, {self.seconds:.2f} s, timed_out={self.timed_out}, "
                f"exception={self.exception!r}, stderr={self.stderr[-500:]!r}, trace={self.trace[-1500:]!r})")


def _mapped_bytes():
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


def run_cli(args, timeout=TIMEOUT, memory=MEMORY):
    """``imm-ns ARGS`` in a forked child limited to ``memory`` more bytes of address space and
    ``timeout`` seconds; returns an :class:`Outcome`."""
    if not sys.platform.startswith("linux"):
        import pytest
        pytest.skip("the isolated runner needs Linux (fork, RLIMIT_AS, /proc)")
    read_fd, write_fd = os.pipe()
    limit = _mapped_bytes() + memory
    start = time.monotonic()
    pid = os.fork()
    if pid == 0:                                   # child: never returns into pytest
        os.close(read_fd)
        report = {"exit_code": None, "stdout": "", "stderr": "", "exception": None, "trace": ""}
        try:
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
            import warnings
            warnings.simplefilter("default")        # filters changed: every warning shows again, once
            from click.testing import CliRunner

            from imm_ns.cli import main
            result = CliRunner().invoke(main, list(args))
            report.update(exit_code=result.exit_code, stdout=result.stdout, stderr=result.stderr)
            exc = result.exception
            if exc is not None and not isinstance(exc, SystemExit):
                report["exception"] = f"{type(exc).__name__}: {str(exc)[:300]}"
                report["trace"] = "".join(traceback.format_exception(*result.exc_info))
        except BaseException as exc:               # noqa: BLE001 - reported to the parent, which fails
            report["exception"] = f"{type(exc).__name__}: {str(exc)[:300]}"
            report["trace"] = traceback.format_exc()
        try:
            data = json.dumps(report).encode()
            view = memoryview(data)
            while view:
                view = view[os.write(write_fd, view):]
        finally:
            os._exit(0)
    os.close(write_fd)
    chunks, timed_out = [], False
    try:
        while True:
            left = timeout - (time.monotonic() - start)
            if left <= 0:
                timed_out = True
                break
            ready, _, _ = select.select([read_fd], [], [], left)
            if not ready:
                continue
            chunk = os.read(read_fd, 1 << 16)
            if not chunk:
                break
            chunks.append(chunk)
    finally:
        os.close(read_fd)
        if timed_out:
            os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    seconds = time.monotonic() - start
    if timed_out:
        return Outcome(None, "", "", "timeout", "", seconds, timed_out=True)
    if not chunks:
        return Outcome(None, "", "", "child died without a report", "", seconds)
    r = json.loads(b"".join(chunks))
    return Outcome(r["exit_code"], r["stdout"], r["stderr"], r["exception"], r["trace"], seconds)
