"""Finite-element cross-check of the assumed-modes model, on Exudyn.

Optional: needs the extra ``pip install 'adeptsim[fe]'`` (PyPI ``exudyn``).  Nothing here is
imported by ``import adeptsim``; :func:`require_exudyn` gives the one-line install hint.

* :mod:`~adeptsim.fe.model`: the five-bar as ANCF cable elements, pins, motors, payload, gravity;
* :mod:`~adeptsim.fe.modal`: locked-motor natural frequencies with mode labels;
* :mod:`~adeptsim.fe.replay`: the actuated angles of a ``simulate`` artefact replayed in the
  FE model, compared side by side with the AMM.
"""

from __future__ import annotations

__all__ = ["require_exudyn", "INSTALL_HINT"]

INSTALL_HINT = "the FE cross-check needs Exudyn: pip install 'adeptsim[fe]' (or pip install exudyn)"


def require_exudyn():
    """Import and return :mod:`exudyn`, or raise :class:`ModuleNotFoundError` with the install hint."""
    try:
        import exudyn
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ModuleNotFoundError(INSTALL_HINT) from exc
    return exudyn
