"""Stage ``shaping``: one row of the report chapter "Beyond the thesis: vibration suppression"
(docs/shaping.md): the case's law (shaped or not, as its ``profile`` says) through the full
elastic simulation twice.

* undamped (``damping_ratio`` 0, whatever the case says): the residual vibration about the
  static equilibrium after ``t_f``, the peak elastic torque, the cycle time, the shaper's
  duration, the path deviation of a task-space shaper and the modal split of the residual
  (:func:`adeptsim.stages.shape_stage.run_case`);
* damped (the option ``damping_ratio``, default 1 % modal damping, with ``settle_band`` and
  ``hold_time``, default 20 um and a 1 s hold): the settling time into that band.

``history``: also keep ``|X - X_static|`` after ``t_f`` of the undamped run (the chapter's
residual figure).  A case the model refuses (an :class:`~adeptsim.errors.AdeptError` of the
law or of the simulation) is an artefact too: its JSON holds ``error`` (the chapter reports
the row as failed) and it has no metrics.
"""

from __future__ import annotations

import numpy as np

from ..artifacts import Quantity, StageResult
from ..canonical import digest
from ..errors import AdeptError, InputError
from .registry import register
from ..spec import Case
from .shape_stage import SECTIONS, run_case

#: The chapter's damped run: 1 % modal damping, settled in a 20 um band held for 1 s.
DAMPED = {"damping_ratio": 0.01, "settle_band": 2e-5, "hold_time": 1.0}
#: Scalar metrics of a row (``summary``): name -> units.
METRICS = {"residual_vibration_m": "m", "max_torque_nm": "N m", "settling_time_s": "s",
           "cycle_time_s": "s", "shaper_duration_s": "s", "path_deviation_m": "m",
           "settling_time_1pct_s": "s"}


def shaping_key(case: Case, o: dict) -> dict:
    """Resolved result-changing options: the damped run's settings (None: no damped run,
    ``damping_ratio`` 0) and whether the residual history is kept."""
    zeta = DAMPED["damping_ratio"] if o.get("damping_ratio") is None else float(o["damping_ratio"])
    damped = None if zeta == 0 else {
        "damping_ratio": zeta,
        "settle_band": DAMPED["settle_band"] if o.get("settle_band") is None else float(o["settle_band"]),
        "hold_time": DAMPED["hold_time"] if o.get("hold_time") is None else float(o["hold_time"])}
    return {"damped": damped, "history": bool(o.get("history"))}


def shaping_variant(key: dict) -> str:
    tag = "history" if key["history"] else "row"
    return f"{tag}-{digest(key, 8)}"


def damped_case(case: Case, damped: dict) -> Case:
    """``case`` with its ``simulation`` damping ratio, settle band and settle time replaced (validated)."""
    data = case.model_dump(mode="json")
    data["simulation"] = {**data["simulation"], **damped}
    return Case.model_validate(data)


@register("shaping", sections=SECTIONS, key=shaping_key, variant=shaping_variant)
def run_shaping(case: Case, upstream: dict, *, damping_ratio=None, settle_band=None, hold_time=None,
                history: bool = False, progress=None) -> StageResult:
    k = shaping_key(case, {"damping_ratio": damping_ratio, "settle_band": settle_band, "hold_time": hold_time,
                           "history": history})
    d = k["damped"]
    if d is not None and not (0 < d["damping_ratio"] < 1 and d["settle_band"] > 0 and d["hold_time"] >= 0):
        raise InputError("damping_ratio", f"damped run {d}: damping_ratio must lie in (0, 1), settle_band > 0 m, "
                         "hold_time >= 0 s")
    sh = case.profile.shaper
    label = "none" if sh is None else (sh.type if sh.space == "task" else f"{sh.type} ({sh.space} space)")
    out = {"set": case.name, "law": case.profile.law, "shaper": label, "damped": d}
    try:  # a case the model refuses is a result of its own (the chapter reports it in its row)
        row = run_case(case, damping_ratio=0.0, history=k["history"],
                       progress=None if progress is None else (lambda f: progress(0.5 * f)))
        if d is not None:
            row["settling_time_1pct_s"] = run_case(
                damped_case(case, d), progress=None if progress is None else (lambda f: progress(0.5 + 0.5 * f)))[
                "settling_time_s"]
    except AdeptError as exc:
        out["error"] = str(exc)
        return StageResult(json=out)
    hist = row.pop("history", None)
    summary = {name: Quantity(np.nan if row.get(name) is None else float(row[name]), u)
               for name, u in METRICS.items() if name in row}
    ds = {"modal_residual": Quantity(np.asarray(row["modal_residual_m"], dtype=float), "m",
                                     "residual amplitude per mode, lowest first (undamped run)")}
    if hist is not None:
        ds["history/t"] = Quantity(np.asarray(hist["t"], dtype=float), "s", "t - t_f, settle window")
        ds["history/deviation"] = Quantity(np.asarray(hist["deviation"], dtype=float), "m", "|X - X_static|")
    out.update(row)  # the --json view (non-finite values become null; the summary keeps them)
    return StageResult(datasets=ds, summary=summary, json=out)
