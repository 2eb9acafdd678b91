"""Stage ``profile``: the motion law sampled along the path, i.e. the task-space trajectory
X(t), X'(t), X''(t) (sections 3.2-3.3), optionally input-shaped, jerk-limited (Ruckig) or
time-optimal under motor limits (TOPP-RA); see docs/shaping.md."""

from __future__ import annotations

import numpy as np

from ..artifacts import Quantity, StageResult
from .registry import register
from ..spec import Case
from ..profile import MotionLaw
from ..trajectory import path_deviation, sample_trajectory, sampled_peaks, trajectory_peaks
from ..binding import build_law, cycle_time_of
from .path_stage import path_of

#: The robot, payload and gravity enter through time_optimal (rigid dynamics) and the modal
#: model of ``frequency: auto`` / ``jerk_time: auto``.
SECTIONS = ("path", "profile", "sampling", "robot", "gravity", "payload")


def profile_sections(case: Case) -> tuple[str, ...]:
    """The sections the profile reads: the robot, payload and gravity only for a law that reads
    them (so a payload sweep of the thesis's laws reuses one profile)."""
    p = case.profile
    if p.law == "elastic_optimal":  # designed on the elastic model and judged by its simulation
        return SECTIONS + ("simulation",)
    reads_robot = (p.law == "time_optimal" or p.jerk_time == "auto"
                   or (p.shaper is not None and p.shaper.frequency == "auto"))
    return SECTIONS if reads_robot else SECTIONS[:3]


def profile_summary(case: Case, law, path, traj) -> dict:
    """The JSON numbers of a sampled trajectory (shared with ``adeptsim shape``)."""
    t_f = cycle_time_of(case, law)
    # piecewise-polynomial laws: exact peaks; shaped laws: samples and both sides of every jump
    p = trajectory_peaks(path, law, t_f) if isinstance(law, MotionLaw) else sampled_peaks(path, law, t_f, traj)
    peaks = (p.max_speed, p.max_accel, p.t_max_speed, p.t_max_accel)
    # a law in path space moves along the path by construction: its deviation is 0 exactly
    dev = path_deviation(path, traj.position, traj.sigma) if getattr(law, "space", "path") == "task" else np.zeros(1)
    out = {"max_speed_m_s": float(peaks[0]), "max_accel_m_s2": float(peaks[1]),
           "t_max_speed_s": float(peaks[2]), "t_max_accel_s": float(peaks[3]),
           "cycle_time_s": t_f, "total_length_m": float(path.length),
           "shaper_duration_s": float(getattr(law, "shaper_duration", 0.0)),
           "path_deviation_m": float(np.max(dev))}
    # a law designed under the motor limits (time_optimal) says on which model and with what
    # predicted peak torque: e.g. design_model "rigid", designed_max_torque_nm, max_torque_limit_nm
    design = getattr(law, "design", None)
    if isinstance(design, dict):
        out.update({k: v for k, v in design.items() if k not in out})
    return out


#: Units and descriptions of the design keys a law may report (``law.design``) in the summary.
_DESIGN_UNITS = {
    "designed_max_torque_nm": ("designed_max_torque", "N m", "peak |tau| of the law on its design model"),
    "max_torque_limit_nm": ("max_torque_limit", "N m", "robot.motors.max_torque"),
    "designed_torque_ratio": ("designed_torque_ratio", "1", "max over motors of designed peak / limit"),
    "designed_limit_ratio": ("designed_limit_ratio", "1", "largest peak / limit of torque, speed, acceleration"),
    "limit_factor": ("limit_factor", "1", "factor of the motor limits the base law is designed for"),
    "max_jerk_m_s3": ("max_jerk", "m/s^3", "jerk limit along the path"),
    "jerk_time_s": ("jerk_time", "s", "width of the moving average that bounds the jerk"),
    "topp_limit_factor": ("topp_limit_factor", "1", "factor of the limits given to TOPP-RA"),
}


def design_summary(js: dict) -> tuple[dict, dict]:
    """The summary quantities and attributes of the design keys of a profile's JSON ``js``."""
    summary = {name: Quantity(np.asarray(js[k], dtype=float) if isinstance(js[k], list) else float(js[k]), u, d)
               for k, (name, u, d) in _DESIGN_UNITS.items() if isinstance(js.get(k), (int, float, list))}
    attrs = {"design_model": js["design_model"]} if isinstance(js.get("design_model"), str) else {}
    return summary, attrs


def design_datasets(law) -> dict:
    """``design/<name>`` datasets of a law that keeps arrays of its design (``elastic_optimal``:
    the nodes of its optimal control problem, the predicted torques, TOPP-RA's rigid profile)."""
    arrays = getattr(law, "design_arrays", None)
    if arrays is None:
        return {}
    return {f"design/{k}": Quantity(np.asarray(v), u, d) for k, (v, u, d) in arrays().items()}


@register("profile", sections=profile_sections, upstream=("path",))
def run_profile(case: Case, upstream: dict, *, progress=None) -> StageResult:
    path = path_of(upstream["path"])  # the exact evaluator of the path artefact
    law = build_law(case, path, progress=progress)
    t_f = cycle_time_of(case, law)
    traj = sample_trajectory(path, law, t_f, case.sampling.rate)
    js = profile_summary(case, law, path, traj)
    design, design_attrs = design_summary(js)
    return StageResult(
        datasets={
            "trajectory/t": Quantity(traj.t, "s", "time (uniform grid; shaped and time-optimal laws add "
                                                  "a node at every acceleration jump)"),
            "trajectory/eta": Quantity(traj.eta, "1", "normalised time t / t_f"),
            "trajectory/sigma": Quantity(traj.sigma, "m", "arc length sigma(t)"),
            "trajectory/sigma_dot": Quantity(traj.sigma_dot, "m/s"),
            "trajectory/sigma_ddot": Quantity(traj.sigma_ddot, "m/s^2"),
            "trajectory/sigma_dddot": Quantity(traj.sigma_dddot, "m/s^3"),
            "trajectory/position": Quantity(traj.position, "m", "X(t)"),
            "trajectory/velocity": Quantity(traj.velocity, "m/s", "X'(t) = T sigma'"),
            "trajectory/acceleration": Quantity(traj.acceleration, "m/s^2",
                                                "X''(t) = T sigma'' + kappa N sigma'^2"),
            "trajectory/speed": Quantity(traj.speed, "m/s"),
            "trajectory/accel_norm": Quantity(traj.accel_norm, "m/s^2"),
            "trajectory/curvature": Quantity(traj.curvature, "1/m"),
            **design_datasets(law),
        },
        summary={
            "max_speed": Quantity(js["max_speed_m_s"], "m/s"),
            "max_accel": Quantity(js["max_accel_m_s2"], "m/s^2"),
            "t_max_speed": Quantity(js["t_max_speed_s"], "s"),
            "t_max_accel": Quantity(js["t_max_accel_s"], "s"),
            "cycle_time": Quantity(t_f, "s"),
            "total_length": Quantity(path.length, "m"),
            "shaper_duration": Quantity(js["shaper_duration_s"], "s", "t_f minus the base law's duration"),
            "path_deviation": Quantity(js["path_deviation_m"], "m", "max distance of X(t) from the path"),
            **design,
        },
        json={k: js[k] for k in ("max_speed_m_s", "max_accel_m_s2", "cycle_time_s", "total_length_m",
                                 "shaper_duration_s", "path_deviation_m", *(getattr(law, "design", None) or ()))
              if k in js},
        attrs=design_attrs,
    )
