"""Stage ``simulate``: the pick-and-place cycle through the elastodynamic model (chapter 4):
inverse dynamics with a perfect joint controller, optionally fed back into the direct model
(``--direct``), metrics of the thesis and the settling time."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..artifacts import Quantity, StageResult
from .. import binding
from ..dynamics.simulate import psd_peaks
from ..dynamics.validity import LINEAR_DEFLECTION_LIMIT, deflection_ratio, linearisation_warning, static_sag
from ..errors import ClosureError, InputError, ReachError
from .registry import register
from ..spec import Case
from .ik_stage import _Traj
from .torques import file_digest, on_case_grid

SECTIONS = ("robot", "gravity", "payload", "path", "profile", "sampling", "ik", "simulation")


def simulate_key(case: Case, o: dict) -> dict:
    """The options of ``simulate`` that change its result (identity and JSON): the formulation,
    whether the direct model is run, and the content of the torque file that drives it."""
    for flag in ("nonlinear", "direct"):
        if not isinstance(o.get(flag, False), (bool, np.bool_)):
            raise InputError(f"--{flag}", f"a flag: true or false, got {o[flag]!r}")
    if o.get("torques") is not None and not o.get("direct"):
        raise InputError("--torques", "applies only with --direct")
    key = {"formulation": "nonlinear" if o.get("nonlinear") else "linearised", "direct": bool(o.get("direct"))}
    if key["direct"] and o.get("torques") is not None:
        key["torques_sha256"] = file_digest(o["torques"])
    return key


def _driven_metrics(m: dict, res, d, tau, band: float, h: float, torques: Path) -> dict:
    """The metrics of the run driven by a torque file as the main ones (the same definitions,
    docs/metrics.md, against the same desired motion); the IDM run's under ``idm_``."""
    from ..dynamics.metrics import compute_metrics

    driven = compute_metrics(res.t, tau, d.q_e, res.X_desired, res.V_desired, res.A_desired, d.X, d.V, d.A,
                             res.X_static, res.i_f, band, res.uniform, h)
    head = {k: m[k] for k in ("formulation", "direct")}
    head.update({"metrics_run": "direct", "torques": str(torques), "torques_sha256": file_digest(torques)})
    both = {k: v for k, v in m.items() if k.startswith("direct_")}  # compare the two runs
    idm = {f"idm_{k}": v for k, v in m.items() if k not in head and k not in both and k != "metrics_run"}
    return {**head, **driven, **both, **idm}


def simulate_variant(key: dict) -> str:
    parts = ["nonlinear"] if key["formulation"] == "nonlinear" else []
    if key["direct"]:
        parts.append("direct")
    if "torques_sha256" in key:
        parts.append(f"torques{key['torques_sha256'][:8]}")
    return "-".join(parts) or "linearised"


def _at(exc: ClosureError) -> str:
    return f"t = {exc.t:.3f} s" if getattr(exc, "t", None) is not None else "a time the model does not report"


def _idm_closure(exc: ClosureError, case: Case, rigid: dict, nonlinear: bool) -> InputError:
    """A loop-closure failure of the inverse model, in the case's terms: a robot whose loops do
    not close at rest under gravity at the pick pose is too soft or too loaded (no cycle time
    helps), else the motion is too fast (a robot that already sags beyond the linearised model's
    range at rest is told so: a 1000 kg payload fails a 50 ms cycle and runs a 0.3 s one)."""
    t_f, t = case.profile.cycle_time, getattr(exc, "t", None)
    robot = case.robot.to_core()
    sag = static_sag(robot, rigid["q_a"][0], rigid["q_p"][0], payload=case.payload,
                     gravity=case.gravity, nonlinear=nonlinear)
    if sag is None:
        return InputError("robot.youngs_modulus",
                          f"the elastic robot cannot hold its own weight at the pick pose (at rest under gravity, "
                          f"payload {case.payload:g} kg, its loops do not close; robot.youngs_modulus = "
                          f"{case.robot.youngs_modulus:g} Pa): stiffen the links (robot.youngs_modulus, "
                          f"robot.proximal.diameter, robot.distal.diameter) or lower the payload; a longer "
                          f"profile.cycle_time does not help")
    when = (f"{_at(exc)} of the {t_f:g} s cycle" if t is None or t <= t_f
            else f"{_at(exc)}, in the hold after the {t_f:g} s cycle")
    soft = ""
    if deflection_ratio(robot, sag) > LINEAR_DEFLECTION_LIMIT:
        soft = (f"; at rest it already sags {1e3 * sag:.3g} mm, beyond the "
                f"{1e3 * LINEAR_DEFLECTION_LIMIT * min(robot.proximal.length, robot.distal.length):.2g} mm where the "
                f"linearised model holds (stiffer links: robot.youngs_modulus, robot.proximal.diameter, "
                f"robot.distal.diameter)")
    return InputError("profile.cycle_time",
                      f"the elastic robot cannot follow this motion (loop closure lost at {when}, payload "
                      f"{case.payload:g} kg): lengthen profile.cycle_time or lower the payload{soft}")


def _ddm_failure(exc: ReachError, torques: Path | None) -> InputError:
    """A failure of the direct model driven by a torque file (the mechanism leaves the region
    where its loops close), in the user's terms."""
    src = f"--torques {torques}" if torques is not None else "--direct"
    if isinstance(exc, ClosureError) and getattr(exc, "t", None) is not None:
        return InputError(src, f"the mechanism cannot follow these torques (loop closure lost at {_at(exc)})")
    return InputError(src, f"the mechanism cannot follow these torques ({exc})")


@register("simulate", sections=SECTIONS, upstream=("profile", "ik"), key=simulate_key, variant=simulate_variant)
def run_simulate(case: Case, upstream: dict, *, direct: bool = False, torques: Path | None = None,
                 nonlinear: bool = False, progress=None, log=None) -> StageResult:
    """The IDM run (perfect joint controller) and, with ``direct``, the direct model driven by
    the IDM's torques or by ``torques`` (a file; its run's metrics are then the main ones and
    the IDM's carry the prefix ``idm_``)."""
    traj = _Traj(upstream["profile"])
    robot = case.robot.to_core()
    ik = upstream["ik"]
    rigid = {k: ik[f"motion/{k}"] for k in ("t", "q_a", "qd_a", "qdd_a", "q_p")}  # the ik stage's joint motion
    sim = case.simulation
    try:
        res = binding.simulate(case, traj, rigid=rigid, nonlinear=nonlinear,
                               progress=None if progress is None else (lambda x: progress(x * (0.5 if direct else 1.0))))
    except ClosureError as exc:
        raise _idm_closure(exc, case, rigid, nonlinear) from None
    m = {"formulation": "nonlinear" if nonlinear else "linearised", "direct": bool(direct),
         "metrics_run": "inverse"}
    m.update(res.metrics)
    prof = upstream["profile"].json  # every simulate JSON carries the cycle time and shaper duration
    m.update({k: prof[k] for k in ("cycle_time_s", "shaper_duration_s", "path_deviation_m") if k in prof})
    ds = {
        "sim/t": Quantity(res.t, "s", "time nodes (a repeated time marks a jump of the acceleration)"),
        "sim/q_a": Quantity(res.q_a, "rad", "actuated coordinates (q11, q21)"),
        "sim/qd_a": Quantity(res.qd_a, "rad/s"),
        "sim/qdd_a": Quantity(res.qdd_a, "rad/s^2"),
        "sim/q_e": Quantity(res.q_e, "m", "elastic coordinates (q_e11, q_e12, q_e21, q_e22 blocks)"),
        "sim/qd_e": Quantity(res.qd_e, "m/s"),
        "sim/qdd_e": Quantity(res.qdd_e, "m/s^2"),
        "sim/q_p": Quantity(res.q_p, "m|rad", "passive coordinates (x12, y12, q12, x22, y22, q22, x, y)"),
        "sim/tau": Quantity(res.tau, "N m", "actuator torques (left, right), eq. 2.50"),
        "sim/X_desired": Quantity(res.X_desired, "m"),
        "sim/V_desired": Quantity(res.V_desired, "m/s"),
        "sim/A_desired": Quantity(res.A_desired, "m/s^2"),
        "sim/X_actual": Quantity(res.X_actual, "m", "elastic geometric model, eqs. 2.66-2.79"),
        "sim/V_actual": Quantity(res.V_actual, "m/s"),
        "sim/A_actual": Quantity(res.A_actual, "m/s^2"),
        "sim/position_error": Quantity(res.position_error, "m", "actual - desired"),
        "sim/velocity_error": Quantity(res.velocity_error, "m/s"),
        "sim/accel_error": Quantity(res.accel_error, "m/s^2"),
        "sim/X_static": Quantity(res.X_static, "m", "static equilibrium at the place point"),
        "sim/uniform": Quantity(res.uniform.astype(np.uint8), "1", "1 on the uniform time grid (spectra)"),
    }
    h = float(m["dt_s"])
    peaks, f, P = psd_peaks(res.q_e[res.uniform], 1.0 / h)
    ds["spectrum/f"] = Quantity(f, "Hz")
    ds["spectrum/psd_q_e"] = Quantity(P, "m^2/Hz", "Welch PSD of q_e summed over the coordinates")
    attrs = {"formulation": m["formulation"], "cycle_time_s": res.cycle_time, "i_f": int(res.i_f),
             "hold_time_s": res.hold_time}
    if direct:
        tau = res.tau if torques is None else on_case_grid(torques, res.t, log)
        try:
            d = binding.direct(case, res, tau, nonlinear=nonlinear,
                               progress=None if progress is None else (lambda x: progress(0.5 + 0.5 * x)))
        except ReachError as exc:  # ClosureError included
            raise _ddm_failure(exc, torques) from None
        ds.update({
            "direct/q_a": Quantity(d.q_a, "rad"), "direct/qd_a": Quantity(d.qd_a, "rad/s"),
            "direct/q_e": Quantity(d.q_e, "m"), "direct/X": Quantity(d.X, "m"),
            "direct/V": Quantity(d.V, "m/s"), "direct/A": Quantity(d.A, "m/s^2"),
            "direct/tau": Quantity(tau, "N m", "torques that drove the direct model"),
        })
        cyc = slice(0, res.i_f + 1)
        m["direct_max_q_a_deviation_rad"] = float(np.max(np.abs(d.q_a[cyc] - res.q_a[cyc])))
        m["direct_max_position_deviation_m"] = float(np.max(np.linalg.norm(d.X[cyc] - res.X_actual[cyc], axis=1)))
        attrs["direct_torques"] = str(torques) if torques is not None else "IDM"
        if torques is not None:
            m = _driven_metrics(m, res, d, tau, sim.settle_band, h, torques)
    if case.robot.motors is not None:
        # the elastic peak torque against the motors' limit (a law designed under the limits,
        # time_optimal, meets them on its design model: the profile's design_model and
        # designed_max_torque_nm, carried over)
        lim = np.asarray(case.robot.motors.max_torque, dtype=float)
        m["torque_limit_nm"] = lim.tolist()
        m["torque_limit_ratio"] = float(np.max(np.asarray(m["max_torque_nm"], dtype=float) / lim))
        m.update({k: prof[k] for k in ("design_model", "designed_max_torque_nm") if k in prof})
    m["deflection_ratio"] = deflection_ratio(robot, m["max_deflection_m"])
    warning = None if nonlinear else linearisation_warning(robot, m["max_deflection_m"])
    if warning:
        m["warning"] = warning
    summary = {
        "max_torque": Quantity(np.asarray(m["max_torque_nm"]), "N m"),
        "rms_accel_error": Quantity(m["rms_accel_error_m_s2"], "m/s^2", "eq. 4.1 over 0..t_f"),
        "max_deflection": Quantity(m["max_deflection_m"], "m", "max |q_e|"),
        "max_position_error": Quantity(m["max_position_error_m"], "m"),
        "settling_time": Quantity(m["settling_time_s"], "s", "after t_f, until |X - X_static| stays in the band"),
        "max_speed": Quantity(m["max_speed_m_s"], "m/s"),
        "max_accel": Quantity(m["max_accel_m_s2"], "m/s^2"),
    }
    if "torque_limit_ratio" in m:
        summary["torque_limit_ratio"] = Quantity(m["torque_limit_ratio"], "1",
                                                 "max over motors of max |tau| / robot.motors.max_torque")
    return StageResult(datasets=ds, summary=summary, json=m, attrs=attrs)
