"""The one exception type the command line turns into a one-line error and exit status 2."""


class InputError(ValueError):
    """Bad user input: the message says what, where, and the allowed values."""


class NoSteadyStateError(InputError):
    """The requested noise strength is below the threshold: gamma*_s < 0."""


class SweepInterrupted(Exception):
    """A DSMC sweep stopped by Ctrl-C with its checkpoints kept; the message says how to resume."""


class MissingResultError(InputError):
    """A DSMC result that was to be read (never simulated) is neither shipped nor cached."""
