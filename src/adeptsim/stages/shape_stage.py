"""Stage ``shape``: how the input shapers hold up when the robot is not the one they were
designed for (docs/shaping.md).

Every shaper is designed on the case's robot (its frequencies, ``frequency: auto``, come from
the nominal modal model) and the shaped and the unshaped law are both run through the full
elastic simulation (:func:`adeptsim.dynamics.simulate.simulate_cycle`) of a robot whose
Young's modulus is scaled by ``r^2``, so that every natural frequency is ``r`` times the design
value (``f ~ sqrt(E)``; the masses are unchanged).  The unshaped reference is the shaper's base
law alone over the same base duration ``t_f - shaper duration`` (the law the shaper is applied
to).

The sensitivity curve of a shaper (``relative_residual``) is its shaped residual vibration at
each ``r`` divided by ONE number: the residual of the unshaped base law on the design robot,
``r = 1`` (``reference_residual_m``).  The curve is thus the shaped residual's own dependence on
``r``, in units of what the shaper was meant to remove, and it is smallest where the shaper is
designed to work.  Dividing each point by the unshaped residual at the same ``r`` instead
would mix in the base law's own residual, which swings by an order of magnitude with ``r`` as
the modes move across the zeros of the base law's spectrum (on set 2, bang-bang: 12 µm at
``r = 1``, 208 µm at ``r = 0.9``), and make the curve jagged.  Both residuals at every ``r`` are
kept (``shaped_residual_m``, ``unshaped_residual_m``).

Besides the total residual (``residual_vibration_m``), the residual motion of the settle
window is split into its modes by a least-squares fit of ``cos``/``sin`` at the natural
frequencies of the place pose (:func:`modal_residual`): in the hold the actuators are still and
the linearised model vibrates exactly at those frequencies, so the fit is exact up to the
period elongation of the integrator.  Per mode, ``modal_ratio`` is the shaped over the
unshaped amplitude at the same ``r``: for one mode driven through a convolution this is the
shaper's own transfer, the closed form ``V(r)`` of a single undamped mode (ZV on the mode it
is designed for: ``|cos(pi r / 2)|``), whatever the base law's spectrum.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..artifacts import Quantity, StageResult
from .registry import register
from ..spec import Case, ShaperSpec
from ..binding import build_law, build_path, sample, simulate
from .profile_stage import profile_summary

SECTIONS = ("robot", "gravity", "payload", "path", "profile", "sampling", "ik", "simulation")
#: Default frequency ratios r = f / f_design.
DEFAULT_RATIOS = (0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3)
#: Modes split out of the residual.
N_FIT = 3


def modal_residual(res, robot, payload: float, n: int = N_FIT) -> np.ndarray:
    """Amplitudes [m] of the residual end-effector vibration in each of the lowest ``n``
    modes: least squares of ``X - X_static`` on the settle window against
    ``cos(w_k t), sin(w_k t)`` (and a constant), ``w_k`` the natural frequencies at the place
    pose; amplitude ``sqrt(a_x^2 + b_x^2 + a_y^2 + b_y^2)`` (module doc)."""
    from ..model.modal import frequencies

    sel = res.uniform & (res.t > res.t[res.i_f] + 1e-12)
    t = res.t[sel] - res.t[res.i_f]
    e = res.X_actual[sel] - res.X_static
    f = np.atleast_1d(frequencies(robot, res.X_desired[-1], payload, n))
    w = 2 * np.pi * f
    G = np.column_stack([np.ones_like(t)] + [fn(wk * t) for wk in w for fn in (np.cos, np.sin)])
    coef, *_ = np.linalg.lstsq(G, e, rcond=None)
    c = coef[1:].reshape(n, 2, 2)  # mode, (cos, sin), (x, y)
    return np.sqrt(np.sum(c**2, axis=(1, 2)))


def run_case(case: Case, *, robot=None, damping_ratio: float | None = None, progress=None,
             history: bool = False) -> dict:
    """Design the law of ``case`` on the case's robot, simulate it on ``robot`` (default: the
    same) and return the metrics: residual vibration, peak torque, settling time, cycle time,
    shaper duration, path deviation and the modal split of the residual."""
    path = build_path(case.path)
    law = build_law(case, path)
    traj = sample(case, path, law)
    prof = profile_summary(case, law, path, traj)
    sim_robot = case.robot.to_core() if robot is None else robot
    res = simulate(case, traj, robot=sim_robot, damping_ratio=damping_ratio, progress=progress)
    m = res.metrics
    return {"residual_vibration_m": float(m["residual_vibration_m"]),
            "max_torque_nm": float(np.max(m["max_torque_nm"])),
            "settling_time_s": float(m["settling_time_s"]),
            "cycle_time_s": prof["cycle_time_s"], "shaper_duration_s": prof["shaper_duration_s"],
            "path_deviation_m": prof["path_deviation_m"],
            "modal_residual_m": modal_residual(res, sim_robot, case.payload).tolist(),
            **({"history": _history(res)} if history else {})}


def _history(res, step: int = 4) -> dict:
    """``|X - X_static|`` [m] against ``t - t_f`` [s] over the settle window (every ``step``-th node)."""
    sel = np.flatnonzero(res.uniform & (res.t >= res.t[res.i_f]))[::step]
    return {"t": (res.t[sel] - res.t[res.i_f]).tolist(),
            "deviation": np.linalg.norm(res.X_actual[sel] - res.X_static, axis=1).tolist()}


def with_shaper(case: Case, shaper: dict | None) -> Case:
    """``case`` with ``profile.shaper`` replaced (None: unshaped)."""
    prof = case.profile.model_copy(update={"shaper": None if shaper is None else ShaperSpec(**shaper)})
    return case.model_copy(update={"profile": prof})


def base_case_of(case: Case, shaper: dict) -> Case:
    """The unshaped reference of a shaped ``case``: its base law alone, over the base law's
    duration ``t_f - shaper duration`` (the law the shaper is applied to, module doc)."""
    shaped = with_shaper(case, shaper)
    path = build_path(case.path)
    law = build_law(shaped, path)
    prof = shaped.profile.model_copy(update={"shaper": None, "cycle_time": float(law.base_duration)})
    return shaped.model_copy(update={"profile": prof})


def sensitivity_curves(case: Case, shapers, ratios, *, modes=(1, 2), space: str = "task", progress=None) -> dict:
    """Residual of each shaper for every frequency ratio, relative to the residual of its
    unshaped base law (same base duration) on the design robot, ``r = 1``; per mode, shaped
    over unshaped amplitude at the same ratio (module doc).  Returns a dict of lists."""
    ratios = [float(r) for r in ratios]
    nominal = case.robot.to_core()
    extra = 0 if 1.0 in ratios else 1  # the reference at r = 1 when it is not one of the ratios
    runs, done = (2 * len(ratios) + extra) * len(shapers), 0
    out = {"ratios": ratios, "modes": list(modes), "space": space, "shapers": {}}

    def step():
        nonlocal done
        done += 1
        if progress:
            progress(done / runs)

    for s in shapers:
        spec = {"type": s, "modes": list(modes), "frequency": "auto", "space": space}
        shaped_case, ref_case = with_shaper(case, spec), base_case_of(case, spec)
        rows = {"shaped": [], "unshaped": []}
        for r in ratios:
            robot = dataclasses.replace(nominal, youngs_modulus=nominal.youngs_modulus * r * r)
            for key, c in (("shaped", shaped_case), ("unshaped", ref_case)):
                rows[key].append(run_case(c, robot=robot, damping_ratio=0.0))
                step()
        if extra:
            reference = run_case(ref_case, robot=nominal, damping_ratio=0.0)["residual_vibration_m"]
            step()
        else:
            reference = rows["unshaped"][ratios.index(1.0)]["residual_vibration_m"]
        tot = {k: np.array([x["residual_vibration_m"] for x in v]) for k, v in rows.items()}
        mod = {k: np.array([x["modal_residual_m"] for x in v]) for k, v in rows.items()}
        out["shapers"][s] = {"relative_residual": (tot["shaped"] / reference).tolist(),
                             "reference_residual_m": float(reference),
                             "shaped_residual_m": tot["shaped"].tolist(),
                             "modal_ratio": (mod["shaped"] / mod["unshaped"]).tolist(),
                             "unshaped_residual_m": tot["unshaped"].tolist(),
                             "unshaped_modal_residual_m": mod["unshaped"].tolist(),
                             "shaper_duration_s": rows["shaped"][0]["shaper_duration_s"],
                             "base_cycle_time_s": float(ref_case.profile.cycle_time)}
    return out


#: What ``relative_residual`` is divided by (part of the artefact's identity: artefacts of the
#: earlier per-ratio normalisation are not reused).
REFERENCE = "unshaped base law at r = 1"


def shape_key(case: Case, o: dict) -> dict:
    return {"shapers": list(o.get("shapers") or ("zv", "zvd", "ei")),
            "ratios": [float(r) for r in (o.get("ratios") or DEFAULT_RATIOS)],
            "modes": [int(m) for m in (o.get("modes") or (1, 2))], "space": o.get("space") or "task",
            "reference": REFERENCE}


def check_modes(case: Case, modes: list[int]) -> None:
    """``modes`` checked against the case's robot: 1 (the lowest) up to its number of elastic
    modes, one to four different ones (one shaper each, convolved)."""
    from ..errors import InputError
    from ..model import build_mechanism

    n = int(build_mechanism(case.robot.to_core()).n_e)
    bad = [m for m in modes if not 1 <= m <= n]
    if bad:
        raise InputError("--mode", f"mode {bad[0]} does not exist: the elastic model of this robot has {n} "
                         f"modes; allowed: 1 (the lowest) to {n}")
    if len(set(modes)) > 4 or len(set(modes)) != len(modes):
        raise InputError("--mode", f"modes {modes}: give one to four different modes")


@register("shape", sections=SECTIONS, key=shape_key)
def run_shape(case: Case, upstream: dict, *, shapers=None, ratios=None, modes=None, space=None,
              progress=None, log=None) -> StageResult:
    k = shape_key(case, {"shapers": shapers, "ratios": ratios, "modes": modes, "space": space})
    from ..errors import InputError
    from ..profile import SHAPERS

    for s in k["shapers"]:
        if s not in SHAPERS:
            raise InputError("--shaper", f"unknown shaper {s!r}; allowed: {', '.join(SHAPERS)}")
    if any(not (0.1 <= r <= 10.0) for r in k["ratios"]):
        raise InputError("--ratios", f"ratios = {k['ratios']}; each f / f_design must lie in [0.1, 10]")
    if k["space"] not in ("path", "task"):
        raise InputError("--space", f"space = {k['space']!r}; allowed: path, task")
    check_modes(case, k["modes"])
    out = sensitivity_curves(case, k["shapers"], k["ratios"], modes=k["modes"], space=k["space"], progress=progress)
    ds = {"sensitivity/ratios": Quantity(np.array(out["ratios"]), "1", "f / f_design (Young's modulus x r^2)")}
    for s, v in out["shapers"].items():
        ds[f"sensitivity/{s}/relative_residual"] = Quantity(
            np.array(v["relative_residual"]), "1",
            "shaped residual at r / residual of the unshaped base law (same base duration) at r = 1")
        ds[f"sensitivity/{s}/reference_residual"] = Quantity(
            np.array(v["reference_residual_m"]), "m", "unshaped base law (same base duration) at r = 1")
        ds[f"sensitivity/{s}/shaped_residual"] = Quantity(np.array(v["shaped_residual_m"]), "m", "shaped law at r")
        ds[f"sensitivity/{s}/unshaped_residual"] = Quantity(np.array(v["unshaped_residual_m"]), "m",
                                                             "base law alone (same base duration) at r")
        ds[f"sensitivity/{s}/modal_ratio"] = Quantity(
            np.array(v["modal_ratio"]), "1", "(ratio, mode): shaped / unshaped amplitude of the mode at the same r")
    summary = {"ratios": Quantity(np.array(out["ratios"]), "1")}
    return StageResult(datasets=ds, summary=summary, json=out, attrs={"space": out["space"]})
