"""The one exception type the command line turns into a one-line error and exit status 2."""


class InputError(ValueError):
    """Bad user input: the message says what, where, and the allowed values."""


class NoSteadyStateError(InputError):
    """The requested noise strength is below the threshold: gamma*_s < 0."""


class SweepInterrupted(Exception):
    """A DSMC sweep stopped by Ctrl-C with its checkpoints kept; the message says how to resume."""


class MissingResultError(InputError):
    """A DSMC result that was to be read (never simulated) is neither shipped nor cached."""


class OutputError(InputError):
    """An output file could not be written (disk full, no permission, a folder in the way).

    The message names the file the user asked for, never a temporary file; the command line
    reports it like bad input (one line, exit status 2).
    """


class CorruptEntry(ValueError):
    """A DSMC cache entry or checkpoint that cannot be trusted; the message says why."""


class RunFailed(RuntimeError):
    """A DSMC run ended without a usable result (no error bar, a non-finite estimate); the message says
    why. Nothing is cached."""
