"""User-facing errors: raised for bad input, printed as one line by the CLI."""


class SwerveError(Exception):
    """An error caused by the user's input or environment, not by a bug.

    The CLI prints ``swerve: <message>`` and exits with status 2, without a traceback.
    """

    exit_code = 2


class RunError(SwerveError):
    """A run that could not do its job although its input was good (flights that errored,
    workers that died): one line, exit status 1."""

    exit_code = 1
