"""The ``imm-ns`` command group and what every command shares: one-line errors with exit status 2,
warnings on stderr, the output-folder check, the cache option's help.

Bad input of any kind ends with one line ``imm-ns: error: ...`` on stderr and exit status 2; a stop
(Ctrl-C, SIGTERM) with exit status 130 and a message saying how to resume; a DSMC run that gives no
usable result with one line and exit status 1.
"""
from __future__ import annotations

import os
import sys
import tempfile
import warnings
from pathlib import Path

import click

from imm_ns import __version__
from imm_ns.errors import InputError, RunFailed, SweepInterrupted

FORMATS = ("text", "csv", "json")


def _fail(message):
    click.echo("imm-ns: error: " + " ".join(str(message).split()), err=True)     # always one line
    sys.exit(2)


def _show_warning(message, category, *args, **kwargs):
    click.echo(f"imm-ns: warning: {message}", err=True)


class _Group(click.Group):
    def main(self, *args, **kwargs):
        kwargs["standalone_mode"] = False
        warnings.showwarning = _show_warning
        try:
            rv = super().main(*args, **kwargs)
        except InputError as exc:
            _fail(str(exc))
        except SweepInterrupted as exc:
            click.echo(f"imm-ns: {exc}", err=True)
            sys.exit(130)
        except click.exceptions.NoArgsIsHelpError as exc:
            click.echo(exc.ctx.get_help())
            sys.exit(0)
        except click.UsageError as exc:
            msg = exc.format_message()
            if exc.ctx is not None and exc.ctx.parent is None and msg.startswith("No such command"):
                name, _, hint = msg.partition(". Did you mean ")
                _fail(f"{name.rstrip('.')}" + (f" (did you mean {hint.rstrip('?')}?)" if hint else "")
                      + f"; allowed commands: {', '.join(sorted(self.commands))} (see imm-ns --help)")
            cmd = f"imm-ns {exc.ctx.info_name} --help" if exc.ctx and exc.ctx.parent else "imm-ns --help"
            _fail(f"{msg} (see {cmd} for the allowed options)")
        except OSError as exc:        # outputs fail as OutputError (naming the file); this is anything else
            names = " -> ".join(str(f) for f in (exc.filename, exc.filename2) if f is not None)
            _fail(f"{names or 'imm-ns'}: {exc.strerror or exc}")
        except RunFailed as exc:
            click.echo("imm-ns: " + " ".join(str(exc).split()), err=True)
            sys.exit(1)
        except (click.exceptions.Abort, KeyboardInterrupt):     # Ctrl-C outside a DSMC run (click: Abort)
            click.echo("imm-ns: interrupted", err=True)
            sys.exit(130)
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        sys.exit(rv if isinstance(rv, int) else 0)


@click.group(cls=_Group, no_args_is_help=True)
@click.version_option(__version__, prog_name="imm-ns")
def main():
    """Navier-Stokes transport coefficients of driven inelastic Maxwell models and hard spheres."""


def check_out(out, where="--out"):
    """An output folder that exists or can be created, checked before any work is done."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"{where}: {out} exists and is not a folder")
    probe = out.absolute()
    while not probe.exists():
        probe = probe.parent
    try:                                           # a real trial (permission bits do not stop root)
        if not probe.is_dir():
            raise NotADirectoryError(str(probe))
        os.rmdir(tempfile.mkdtemp(prefix=".imm-ns-probe.", dir=probe))
    except OSError:
        raise InputError(f"{where}: cannot write into {out} ({probe} is not a writable folder)") from None
    return out


def stderr_line(text):
    click.echo(text, err=True)


CACHE_HELP = "Writable DSMC cache folder [default: $IMM_NS_CACHE, else the per-user cache folder]; the results " \
             "shipped with imm-ns are always found."


def given(name):
    """Whether the option ``name`` was set on the command line (not left at its default)."""
    src = click.get_current_context().get_parameter_source(name)
    return src not in (None, click.core.ParameterSource.DEFAULT)


def check_ihs_q(model, q):
    """IHS has the hard-sphere exponent q = 1/2: another --q with --model ihs is an error."""
    from imm_ns.models.ihs import Q_HS
    from imm_ns.models.state import as_number
    if model == "ihs" and given("q") and as_number(q, "--q") != Q_HS:
        raise InputError(f"--q: inelastic hard spheres have the exponent q = 1/2 fixed, got {q}; allowed: "
                         "omit --q (or 0.5) with --model ihs, or --model imm")


