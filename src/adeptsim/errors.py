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


def os_error_message(exc: OSError, default_path: object = None) -> str:
    """One line for a file-system failure while reading or writing: ``PATH: reason``.

    HDF5 reports a failed write (a full disk) as an OSError whose text is a block of its own
    fields (``Can't close file (file write failed: time = ..., filename = '...', ..., errno =
    28, error message = 'No space left on device', buf = ...)``); the file name and the
    reason are taken from it."""
    import re

    text = " ".join(str(exc.strerror or exc).split())
    m = re.search(r"error message = '([^']*)'", text)
    f = re.search(r"filename = '([^']*)'", text)
    reason = m.group(1) if m else text
    path = f.group(1) if f else (exc.filename or default_path)
    target = f" -> {exc.filename2}" if getattr(exc, "filename2", None) else ""
    return f"{path}{target}: {reason}" if path is not None else reason


def _h5_close_noise(exc_type, exc_value) -> bool:
    text = str(exc_value) if exc_value is not None else ""
    return exc_type is not None and issubclass(exc_type, RuntimeError) \
        and "decrement id ref count" in text and "write failed" in text


def quiet_failed_close_noise() -> None:
    """Keep h5py's finalizers quiet after a write that failed (a full disk): the failed write
    is raised and reported in one line, and then each of the file's HDF5 objects, freed,
    prints its own traceback ("Can't decrement id ref count (file write failed ...)") through
    ``sys.excepthook`` and "Exception ignored in ..." through ``sys.unraisablehook``.  Those,
    and only those (a RuntimeError of that text, raised in h5py's ``_objects.pyx``), are
    dropped; everything else goes to the hooks that were there.  Installed once per process."""
    import sys

    if getattr(sys.unraisablehook, "_adeptsim_h5_quiet", False):
        return
    previous_unraisable, previous_except = sys.unraisablehook, sys.excepthook

    def unraisable_hook(unraisable) -> None:
        if not _h5_close_noise(unraisable.exc_type, unraisable.exc_value):
            previous_unraisable(unraisable)

    def except_hook(exc_type, exc_value, tb) -> None:
        last = tb
        while last is not None and last.tb_next is not None:
            last = last.tb_next
        in_h5py = last is not None and last.tb_frame.f_code.co_filename.endswith("_objects.pyx")
        if not (in_h5py and _h5_close_noise(exc_type, exc_value)):
            previous_except(exc_type, exc_value, tb)

    unraisable_hook._adeptsim_h5_quiet = True  # type: ignore[attr-defined]
    sys.unraisablehook, sys.excepthook = unraisable_hook, except_hook
