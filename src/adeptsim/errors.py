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
