"""Guards of the command line that act before any computation: outputs that cannot be
written, and Ctrl-C during start-up.

* :func:`check_writable` refuses, in one line and before a stage runs, an output that could
  not be written at the end (``-o`` in a read-only folder or under ``/proc``, ``collect --csv``
  there, ``report --out`` naming a file): it probes the nearest existing folder by creating
  and removing a temporary file, which is what the final atomic write will need.
* :func:`quiet_startup_interrupts` (installed when :mod:`adeptsim.cli` is imported, before the
  heavy imports) and :func:`run_main` (the console script) make Ctrl-C at any moment end as an
  interrupt during a stage ends: ``adeptsim: interrupted; no artefact written``, exit 130, no
  traceback.

This module is loaded first at start-up: at import it needs only ``os`` and ``sys`` (both
loaded with the interpreter), so that the interrupt hook is in place before anything that
takes time is imported; the rest is imported where it is used.
"""

from __future__ import annotations

import os
import sys

TYPE_CHECKING = False  # not typing.TYPE_CHECKING: importing typing costs ~0.1 s before the hook is in place
if TYPE_CHECKING:
    from pathlib import Path
    from typing import Callable, Literal

INTERRUPTED = "adeptsim: interrupted; no artefact written"
EXIT_INTERRUPTED = 130

_PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # .../adeptsim
_announced = False


def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_writable(path: Path | str | None, *, kind: Literal["file", "folder"] = "file",
                   option: str = "-o") -> None:
    """Raise :class:`ArtifactError` if ``path`` (a file to write, or a folder to create and
    fill) could not be written; ``option`` names what the user gave.  ``None``: nothing to
    check.  Leaves nothing behind."""
    import tempfile
    from pathlib import Path

    from ..errors import ArtifactError

    if path is None:
        return
    path = Path(path)
    label = f"{option} {path}" if option else str(path)
    if kind == "folder" and path.exists() and not path.is_dir():
        raise ArtifactError(f"{label}: is a file, not a folder; give a folder to write into")
    if kind == "file" and path.is_dir():
        raise ArtifactError(f"{label}: is a folder; give a file name")
    anchor = _nearest_existing(path if kind == "folder" else path.parent)
    if not anchor.is_dir():
        raise ArtifactError(f"{label}: {anchor} is a file, not a folder; cannot write under it")
    try:
        fd, probe = tempfile.mkstemp(prefix=".adeptsim-probe-", dir=anchor)
    except OSError as exc:
        reason = exc.strerror or exc.__class__.__name__
        raise ArtifactError(f"{label}: cannot write in {anchor} ({reason}); choose another "
                            f"{'folder' if kind == 'folder' else 'file'}") from None
    os.close(fd)
    os.unlink(probe)


def check_outputs(output: Path | str | None, root: Path | str = "outputs") -> None:
    """The writes of a stage command: its ``-o`` file (if given) and the output folder
    ``root`` (the artefact store and the case folders)."""
    check_writable(output)
    check_writable(root, kind="folder", option="output folder")


# ---- interrupts ------------------------------------------------------------------------------


def announce_interrupt() -> None:
    """Print the interrupt line on stderr (once per process)."""
    global _announced
    if not _announced:
        _announced = True
        sys.stderr.write(INTERRUPTED + "\n")
        sys.stderr.flush()


def _through_adeptsim(tb) -> bool:
    while tb is not None:
        if tb.tb_frame.f_code.co_filename.startswith(_PACKAGE):
            return True
        tb = tb.tb_next
    return False


def quiet_startup_interrupts() -> None:
    """Make an uncaught Ctrl-C raised inside adeptsim's code (its imports at start-up, before
    :func:`run_main` can catch anything) end with the interrupt line and exit 130 instead of a
    traceback.  Other uncaught exceptions, and interrupts elsewhere in a program that imports
    adeptsim, go to the previous ``sys.excepthook``."""
    previous = sys.excepthook
    if getattr(previous, "_adeptsim", False):
        return

    def hook(exc_type, exc, tb):
        if issubclass(exc_type, KeyboardInterrupt) and _through_adeptsim(tb):
            try:
                sys.stdout.flush()
            except Exception:  # noqa: BLE001 (exiting anyway)
                pass
            announce_interrupt()
            os._exit(EXIT_INTERRUPTED)  # no cleanup to run: nothing has been written yet
        previous(exc_type, exc, tb)

    hook._adeptsim = True  # type: ignore[attr-defined]
    sys.excepthook = hook


def _redeliver_interrupts(previous: Callable) -> Callable:
    """A ``sys.unraisablehook`` that does not lose a Ctrl-C: a KeyboardInterrupt raised while a
    finalizer or weakref callback runs cannot propagate (Python would print "Exception ignored
    in ..." with a traceback and carry on), so it is raised again in the main flow."""

    def hook(unraisable) -> None:
        if unraisable.exc_type is not None and issubclass(unraisable.exc_type, KeyboardInterrupt):
            import _thread
            import threading

            # from another thread, a moment later: raised here it would be lost again
            threading.Timer(0.01, _thread.interrupt_main).start()
            return
        previous(unraisable)

    return hook


def _one_line_warnings() -> None:
    """adeptsim's own warnings (a renamed case key) as one line on stderr, each once."""
    import warnings

    from ..errors import RenamedKeyWarning

    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, RenamedKeyWarning):
            sys.stderr.write(f"adeptsim: warning: {message}\n")
        else:
            shown(message, category, filename, lineno, file, line)

    warnings.showwarning = show


def run_main(app: Callable[[], object]) -> None:
    """Run the Typer ``app`` as the console script.  Typer turns a Ctrl-C outside the commands'
    own handling (e.g. during a command's imports) into a silent exit 130 (``Exit(130) from``
    the KeyboardInterrupt); here that one gets the interrupt line like every other interrupt.
    A command that handled the interrupt itself (and said so) is left alone; an interrupt that
    lands in a finalizer is raised again rather than lost (:func:`_redeliver_interrupts`)."""
    sys.unraisablehook = _redeliver_interrupts(sys.unraisablehook)
    _one_line_warnings()
    try:
        app()
    except SystemExit as exc:
        converted = isinstance(getattr(exc.__context__, "__cause__", None), KeyboardInterrupt)
        if exc.code == EXIT_INTERRUPTED and converted:
            announce_interrupt()
        raise
    except KeyboardInterrupt:
        announce_interrupt()
        raise SystemExit(EXIT_INTERRUPTED) from None


quiet_startup_interrupts()  # on import: adeptsim.cli imports this module before anything heavy
