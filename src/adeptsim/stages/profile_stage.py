"""Stage ``profile``: the motion law sampled along the path, i.e. the task-space trajectory
X(t), X'(t), X''(t) (sections 3.2-3.3)."""

from __future__ import annotations

from ..artifacts import Quantity, StageResult
from ..pipeline import register
from ..spec import Case
from ..trajectory import sample_trajectory, trajectory_peaks
from .common import build_law, build_path


@register("profile", sections=("path", "profile", "sampling"), upstream=("path",))
def run_profile(case: Case, upstream: dict) -> StageResult:
    # The path artefact has been checked against this case's path section (same hash), so the
    # exact evaluator rebuilt from the case is the one that made it.
    path = build_path(case.path)
    law = build_law(case)
    t_f = case.profile.cycle_time
    traj = sample_trajectory(path, law, t_f, case.sampling.rate)
    peaks = trajectory_peaks(path, law, t_f)
    return StageResult(
        datasets={
            "trajectory/t": Quantity(traj.t, "s", "time"),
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
        },
        summary={
            "max_speed": Quantity(peaks.max_speed, "m/s"),
            "max_accel": Quantity(peaks.max_accel, "m/s^2"),
            "t_max_speed": Quantity(peaks.t_max_speed, "s"),
            "t_max_accel": Quantity(peaks.t_max_accel, "s"),
            "cycle_time": Quantity(t_f, "s"),
            "total_length": Quantity(path.length, "m"),
        },
        json={"max_speed_m_s": float(peaks.max_speed), "max_accel_m_s2": float(peaks.max_accel),
              "cycle_time_s": float(t_f), "total_length_m": float(path.length)},
    )
