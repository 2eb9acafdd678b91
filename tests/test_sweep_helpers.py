"""Evaluators for the sweep tests (imported by the Dask workers, which get the test process's
sys.path): a worker that dies on its first attempt at a case.  No tests here."""

from __future__ import annotations

import os
from pathlib import Path


def die_once(case, *, overrides=None, stage="simulate", options=None, write=False, out_root="outputs", **kw):
    """Kill this worker process at the first call of the sweep (marker file), then evaluate."""
    from adeptsim.study.evaluate import evaluate

    marker = Path(out_root) / "died-once"
    if not marker.exists():
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.write_text(str(os.getpid()))
        os._exit(1)
    return evaluate(case, overrides=overrides, stage=stage, options=options, write=write, out_root=out_root, **kw)


def die_at_payload_3(case, *, overrides=None, stage="simulate", options=None, write=False, out_root="outputs", **kw):
    """Kill this worker process whenever the case has ``payload=3.0`` (a case that always kills
    its worker), leaving a marker file per death; evaluate every other case."""
    from adeptsim.study.evaluate import evaluate

    if "payload=3.0" in (overrides or []):
        marker = Path(out_root) / f"died-{os.getpid()}"
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.write_text("payload=3.0")
        os._exit(1)
    return evaluate(case, overrides=overrides, stage=stage, options=options, write=write, out_root=out_root, **kw)
