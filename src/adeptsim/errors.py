"""Typed errors of adeptsim.

The numerical core raises these; the CLI maps them to a one-line message and exit code 2.
"""


class AdeptError(Exception):
    """Base class of every error adeptsim reports to a user (exit code 2)."""


class InputError(AdeptError):
    """An input value is not allowed.

    Parameters
    ----------
    field:
        Dotted name of the case field at fault (e.g. ``"path.blend.e"``), or ``""``.
    message:
        What is wrong and what is allowed.
    """

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}" if field else message)


class RenamedKeyWarning(FutureWarning):
    """A case key under its old name: accepted for one release, then refused.  The command
    line prints it as one line on stderr (``adeptsim: warning: ...``)."""


class ReachError(AdeptError):
    """A configuration or trajectory leaves the workspace or comes too close to a singularity."""


class ArtifactError(AdeptError):
    """An HDF5 artefact is missing, corrupt, of the wrong stage or made from other inputs."""


class ClosureError(ReachError):
    """The deformed mechanism cannot close its loops at time ``t`` [s] (the elastic
    deformation is too large, e.g. torques or a cycle far beyond what the robot can follow).

    ``t`` is the time on the simulated trajectory, ``None`` if unknown; the stage layer names
    the case field or option that produced the motion."""

    def __init__(self, message: str, t: float | None = None):
        self.t = t
        super().__init__(message)


def os_reason(exc: OSError) -> str:
    """The file system's words for a failed read or write ("No space left on device").

    HDF5 reports a failure of its own I/O as an OSError whose text is a block of its fields
    (``Can't close file (file write failed: time = ..., filename = '...', ..., errno = 28,
    error message = 'No space left on device', buf = ...)``); the reason is taken from it."""
    import re

    text = " ".join(str(getattr(exc, "strerror", None) or exc).split())
    m = re.search(r"error message = '([^']*)'", text)
    return m.group(1) if m else (text or exc.__class__.__name__)


def os_error_message(exc: OSError, default_path: object = None) -> str:
    """One line for a file-system failure while reading or writing: ``PATH: reason``
    (:func:`os_reason`; the file is named by the error, or by HDF5's block of fields)."""
    import re

    reason = os_reason(exc)
    f = re.search(r"filename = '([^']*)'", " ".join(str(exc).split()))
    path = f.group(1) if f else (exc.filename or default_path)
    target = f" -> {exc.filename2}" if getattr(exc, "filename2", None) else ""
    return f"{path}{target}: {reason}" if path is not None else reason
