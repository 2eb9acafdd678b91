"""Stage ``track``: the closed-loop run of the cycle with the direct model (eq. 2.46) under the
joint controller of the case's ``control`` section (docs/control.md).

The inputs are the upstream artefacts, read and not recomputed: the perfect-controller run of
``simulate`` (the planned joint motion of ``ik``'s ``motion/*`` on the integration grid plus the
hold, its elastic torques, the desired end-effector motion and the static place point) is the
reference of the loop and, with ``control.feedforward: elastic``, its feedforward.  Before it
simulates, the stage analyses the linearised sampled loop at the pick pose
(:mod:`adeptsim.control.linear`) and says on the log when it predicts an unstable loop.

A run that diverges is a result, not an error: ``stable: false`` in the JSON (the metrics that
need the hold window are null), a line on the log, exit 0.
"""

from __future__ import annotations


import numpy as np

from .. import binding
from ..artifacts import Quantity, StageResult
from ..canonical import jsonable
from ..errors import InputError
from ..spec import Case
from .ik_stage import _Traj
from .registry import register

SECTIONS = ("robot", "gravity", "payload", "path", "profile", "sampling", "ik", "simulation", "control")


def require_control(case: Case, stage: str):
    """``case.control``, or the one-line error naming the missing section."""
    if case.control is None:
        raise InputError("control", f"the '{stage}' stage needs a control section (control: {{type: pd, "
                         "bandwidth_hz: ..., rotor_inertia: [l, r]}}, see `adeptsim schema` and docs/control.md)")
    return case.control


def track_key(case: Case, o: dict) -> dict:
    """``track`` has no options; a case without ``control`` is refused here, before any stage runs."""
    require_control(case, "track")
    return {}


def reference_from(sim):
    """The perfect-controller run (:class:`~adeptsim.dynamics.simulate.SimulationResult`) stored
    in the ``simulate`` artefact ``sim``."""
    from ..dynamics.simulate import SimulationResult

    d = {k: np.asarray(sim[f"sim/{k}"]) for k in (
        "t", "q_a", "qd_a", "qdd_a", "q_e", "qd_e", "qdd_e", "q_p", "tau", "X_desired", "V_desired", "A_desired",
        "X_actual", "V_actual", "A_actual", "position_error", "velocity_error", "accel_error", "X_static")}
    return SimulationResult(**d, cycle_time=float(sim.attrs["cycle_time_s"]), hold_time=float(sim.attrs["hold_time_s"]),
                            i_f=int(sim.attrs["i_f"]), uniform=np.asarray(sim["sim/uniform"]).astype(bool),
                            metrics=dict(sim.json), info={})


@register("track", sections=SECTIONS, upstream=("profile", "ik", "simulate"), key=track_key)
def run_track(case: Case, upstream: dict, *, progress=None, log=None) -> StageResult:
    """The closed-loop run of the cycle (module docstring)."""
    require_control(case, "track")
    say = log if log is not None else (lambda _m: None)
    traj = _Traj(upstream["profile"])
    ref = reference_from(upstream["simulate"])
    q_ik = np.asarray(upstream["ik"]["motion/q_a"])
    if q_ik.shape[0] > ref.t.size or not np.allclose(ref.q_a[: q_ik.shape[0]], q_ik, rtol=0.0, atol=1e-9):
        raise InputError("simulate", "the simulate artefact's joint motion is not the ik artefact's; re-run simulate")
    ctl = binding.controller(case)
    loop = binding.servo_loop(case)
    la = binding.loop_analysis(case, ref.q_a[0], ctl, loop)
    if not la.stable:
        say(_unstable(la, "the pick pose", case))
    if progress is not None:
        progress(0.05)
    r = binding.track(case, traj, ctl, loop, reference=ref)
    if progress is not None:
        progress(1.0)
    if not r.stable:
        say(f"track: the closed loop DIVERGED at t = {float(r.t[-1]):.4g} s ({r.status}); stable: false, "
            "the arrays stop there")
    m = dict(r.metrics)
    m["end_effector_error_m"] = float(np.max(np.linalg.norm(r.position_error, axis=1)))
    m["max_deviation_from_perfect_m"] = float(np.max(np.linalg.norm(r.deviation, axis=1)))
    m["perfect_residual_vibration_m"] = float(ref.metrics["residual_vibration_m"])
    m["perfect_settling_time_s"] = ref.metrics.get("settling_time_s")
    m["predicted_stable"] = bool(la.stable)
    m["predicted_spectral_radius"] = float(la.spectral_radius)
    m["pick_gain_margin_db"] = [float(x) for x in la.gain_margin_db]
    m["pick_phase_margin_deg"] = [float(x) for x in la.phase_margin_deg]
    info = dict(r.info)
    info["torque_limit_nm"] = info.pop("max_torque_nm")      # the motors' limit, not the run's peak
    m.update({k: v for k, v in info.items() if k != "status"})
    m["status"] = r.status
    m["stable"] = bool(r.stable)
    m = jsonable(m)
    ds = {
        "track/t": Quantity(r.t, "s", "time nodes (a repeated time marks a jump); stop where a run diverged"),
        "track/q_a": Quantity(r.q_a, "rad", "actual actuated angles (q11, q21)"),
        "track/qd_a": Quantity(r.qd_a, "rad/s"),
        "track/q_e": Quantity(r.q_e, "m", "elastic coordinates"),
        "track/q_ref": Quantity(r.q_ref, "rad", "planned joint motion (the reference of the loop)"),
        "track/tracking_error": Quantity(r.tracking_error, "rad", "q_ref - q_a"),
        "track/tau_cmd": Quantity(r.tau_cmd, "N m", "torque commanded (feedforward + feedback)"),
        "track/tau": Quantity(r.tau, "N m", "torque applied (the command clipped to robot.motors.max_torque)"),
        "track/tau_ff": Quantity(r.tau_ff, "N m", "feedforward torque"),
        "track/X": Quantity(r.X, "m", "actual end-effector position (deformed mechanism)"),
        "track/X_desired": Quantity(r.X_desired, "m"),
        "track/position_error": Quantity(r.position_error, "m", "X - X_desired"),
        "track/deviation": Quantity(r.deviation, "m", "X minus the perfect controller's"),
        "track/X_static": Quantity(r.X_static, "m", "static equilibrium at the place point"),
        "perfect/t": Quantity(ref.t, "s", "the perfect-controller run of simulate"),
        "perfect/X": Quantity(ref.X_actual, "m", "end-effector position of the perfect-controller run"),
        "perfect/X_desired": Quantity(ref.X_desired, "m"),
    }
    attrs = {"cycle_time_s": float(ref.cycle_time), "hold_time_s": float(ref.hold_time), "i_f": int(r.i_f),
             "stable": int(bool(r.stable)), "status": r.status}
    summary = {
        "max_tracking_error": Quantity(np.asarray(r.metrics["max_tracking_error_rad"]), "rad", "per motor"),
        "max_torque": Quantity(np.asarray(r.metrics["max_torque_nm"]), "N m", "applied, per motor"),
        "stable": Quantity(int(bool(r.stable)), "1", "1: the run did not diverge"),
    }
    return StageResult(datasets=ds, summary=summary, json=m, attrs=attrs)


def why_unstable(rho: float, rotor, modal_damping: float) -> str:
    """What to change when the analysis predicts an unstable loop (``rho`` = max |z|)."""
    if not any(rotor):
        return ("with no rotor inertia (control.rotor_inertia: [0, 0], the thesis model) a sampled loop is unstable "
                "for all but low bandwidths: give the motors' rotor inertia (docs/control.md)")
    if modal_damping == 0 and rho < 1.0 + 1e-3:
        return ("the undamped elastic modes (simulation.damping_ratio: 0) sit on the unit circle, which the loop "
                "barely moves: give the modal damping (docs/control.md)")
    return "lower control.bandwidth_hz or control.delay_samples, or raise control.servo_rate_hz"


def _unstable(la, where: str, case: Case) -> str:
    return (f"the linear analysis at {where} predicts an UNSTABLE loop (closed-loop spectral radius "
            f"{la.spectral_radius:.6g} >= 1 at {la.rate_hz:g} Hz, delay {la.delay} samples); "
            + why_unstable(la.spectral_radius, case.control.rotor_inertia, case.simulation.damping_ratio)
            + "; simulating anyway")
