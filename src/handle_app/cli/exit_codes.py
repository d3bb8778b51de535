"""Exit codes of ``handle-app``."""

from enum import IntEnum


class ExitCode(IntEnum):
    """What a run of ``handle-app`` ended with."""

    OK = 0
    PROBLEMS = 1  # finished, but with problems the output names
    ERROR = 2  # could not do the job: bad input, usage
    INTERNAL = 70  # a bug: run with --debug and report it
    INTERRUPTED = 130  # Ctrl-C or SIGTERM
    BROKEN_PIPE = 141  # the reader closed the pipe (128 + SIGPIPE, as Unix tools end)
