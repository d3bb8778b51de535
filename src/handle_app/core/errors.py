"""The one typed error hierarchy of handle-app.

Every error the core raises on purpose is a :class:`HandleError`. Its message is
written for the user: it names the file, element, camera or frame concerned and,
where there is one, says what to do. The CLI prints ``str(error)`` as one line; the
GUI shows it in a dialog.
"""

from __future__ import annotations

from pathlib import Path


class HandleError(Exception):
    """Base of every error handle-app raises on purpose."""


class SessionError(HandleError):
    """A session cannot be opened, created or written."""


class SessionFormatError(SessionError):
    """A session file is malformed, incomplete or inconsistent.

    Attributes:
        file: the offending file, relative to the session where known.
        element: the XML element (or FileStorage node) concerned, if any.
        problem: what is wrong, in words.
    """

    def __init__(self, file: str | Path, problem: str, *, element: str | None = None) -> None:
        self.file = str(file)
        self.element = element
        self.problem = problem
        where = f"{self.file}: <{element}>: " if element else f"{self.file}: "
        super().__init__(where + problem)


class SessionMissingFileError(SessionFormatError):
    """A file the session names (or needs) does not exist."""

    def __init__(self, file: str | Path, *, named_by: str | None = None) -> None:
        by = f" (named by {named_by})" if named_by else ""
        super().__init__(file, f"file is missing{by}; restore it or fix the reference")


class SessionExistsError(SessionError):
    """A session (or other output) already exists where a new one would be written."""


class SessionBusyError(SessionError):
    """Another process is writing the session (it holds the session's lock).

    Attributes:
        pid, host: the holder's, where its lock file says (None where not).
        doing: what it does ("processed", "written (the calibration)").
    """

    def __init__(
        self, message: str, *, pid: int | None = None, host: str | None = None, doing: str = "written"
    ) -> None:
        super().__init__(message)
        self.pid = pid
        self.host = host
        self.doing = doing


class OutputTargetError(HandleError):
    """A file cannot be written where it was asked to be (a device, a link, a session's own
    file, a missing folder, no permission); nothing was written."""


class OptionError(HandleError):
    """An option of a job is out of its range or of the wrong kind (the message names the
    option and says what it takes); nothing was read or written."""


class CancelledError(HandleError):
    """The user stopped a long job; it stopped at a step boundary and wrote nothing."""


class CalibrationError(HandleError):
    """A calibration could not be computed or failed its checks (nothing was written)."""


class ImageError(HandleError):
    """An image could not be read or decoded."""


class CaptureError(HandleError):
    """A camera could not be opened, configured or read."""


class ProcessingError(HandleError):
    """A frame set could not be processed."""


class SynthError(HandleError):
    """The synthetic rig was asked for something it cannot render."""


class BatchError(HandleError):
    """A batch cannot start, or a worker cannot do its part (the message names the
    session and the worker)."""
