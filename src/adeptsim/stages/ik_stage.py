"""Stage ``ik``: rigid joint-space trajectory of the five-bar, its conditioning and spectral
content (sections 2.2.1, 2.2.3 and 3.3); and ``workspace``: reachability and singularity
maps on a grid (``adeptsim ik CASE --workspace``)."""

from __future__ import annotations

import numpy as np

from ..artifacts import Quantity, StageResult
from ..errors import InputError, ReachError
from ..binding import rigid_joint_motion
from ..kinematics import check_reachable, joint_trajectory, workspace_map
from .registry import register
from ..spec import Case
from ..spectral import band_energy, psd

#: Case keys the rigid kinematics depends on (not the elastic properties).
GEOMETRY = ("robot.base_offset", "robot.proximal.length", "robot.distal.length", "robot.working_mode")
#: Bands [Hz] whose joint-acceleration energy is stored (section 3.3 compares energy above 50 Hz).
BANDS_HZ = ((0.0, 10.0), (10.0, 50.0), (50.0, 200.0), (200.0, 1000.0), (50.0, np.inf))


class _Traj:
    """The trajectory artefact's arrays under the names ``joint_trajectory`` expects."""

    def __init__(self, art):
        self.t = art["trajectory/t"]
        self.position = art["trajectory/position"]
        self.velocity = art["trajectory/velocity"]
        self.acceleration = art["trajectory/acceleration"]


def _reach_error(exc: ReachError, case: Case, robot, traj) -> InputError:
    """A trajectory out of reach, in the case's terms: the pick point (``path.pick``), the place
    point (``path.pick`` + ``path.traverse``) or a point along the path, with what is allowed."""
    margin = case.ik.singularity_margin
    ends = [("path.pick", "the pick point", 0), ("path.traverse", "the place point (path.pick + path.traverse)", -1)]
    field, what = "path", "the path (path.pick, path.lift, path.traverse, path.blend)"
    for key, name, k in ends:
        try:
            check_reachable(robot, traj.t[[k]], traj.position[[k]], margin=margin)
        except ReachError:
            field, what = key, name
            break
    p, d = robot.proximal.length, robot.distal.length
    return InputError(field, f"{what} leaves the reach of the robot: {exc}; allowed: points at "
                      f"{abs(p - d):.4g} to {p + d:.4g} m from each actuated joint (robot.base_offset = "
                      f"{robot.base_offset:g} m), away from singularities (ik.singularity_margin = {margin:g})")


@register("ik", sections=GEOMETRY + ("path", "profile", "sampling", "ik"), upstream=("profile",))
def run_ik(case: Case, upstream: dict) -> StageResult:
    robot = case.robot.to_core()
    traj = _Traj(upstream["profile"])
    try:
        meas = check_reachable(robot, traj.t, traj.position, margin=case.ik.singularity_margin)
    except ReachError as exc:
        raise _reach_error(exc, case, robot, traj) from None
    joints = joint_trajectory(robot, traj)
    motion = rigid_joint_motion(case, traj)  # on the elastic models' integration grid
    q, qd, qdd = joints["q"], joints["qd"], joints["qdd"]
    qdd_a = qdd[:, [0, 2]]
    rate = case.sampling.rate
    f, P, info = psd(qdd_a, rate)
    hi = f[-1]
    bands = np.array([[lo, min(up, hi)] for lo, up in BANDS_HZ])
    energies = np.array([band_energy(f, P, lo, up) for lo, up in bands])  # (n_bands, 2)
    max_rate = np.max(np.abs(qd[:, [0, 2]]), axis=0)
    max_acc = np.max(np.abs(qdd_a), axis=0)
    min_trans = float(np.min(meas["transmission"]))
    return StageResult(
        datasets={
            "joints/t": Quantity(traj.t, "s"),
            "joints/q": Quantity(q, "rad", "[q11, q12, q21, q22] absolute link angles (unwrapped)"),
            "joints/qd": Quantity(qd, "rad/s", "joint rates, eqs. 2.80-2.83"),
            "joints/qdd": Quantity(qdd, "rad/s^2", "joint accelerations, eqs. 2.84-2.85"),
            "motion/t": Quantity(motion["t"], "s", "integration grid of the cycle (simulate's time nodes up to "
                                                  "t_f; a repeated time marks a jump of the acceleration)"),
            "motion/q_a": Quantity(motion["q_a"], "rad", "actuated coordinates (q11, q21) on motion/t"),
            "motion/qd_a": Quantity(motion["qd_a"], "rad/s"),
            "motion/qdd_a": Quantity(motion["qdd_a"], "rad/s^2", "left and right limits at a repeated time"),
            "motion/q_p": Quantity(motion["q_p"], "m|rad", "rigid passive coordinates (x12, y12, q12, x22, y22, "
                                                         "q22, x, y)"),
            "conditioning/serial": Quantity(meas["serial"], "1", "type I figure |sin(q_i2 - q_i1)| per leg"),
            "conditioning/parallel": Quantity(meas["parallel"], "1", "type II figure |sin(q12 - q22)|"),
            "conditioning/transmission": Quantity(meas["transmission"], "1",
                                                  "inverse condition number of dX/dq_a"),
            "spectrum/f": Quantity(f, "Hz"),
            "spectrum/psd_qdd_a": Quantity(P, "(rad/s^2)^2/Hz",
                                           "Welch PSD of the actuated joint accelerations [left, right]"),
            "spectrum/bands": Quantity(bands, "Hz", "band edges [lo, hi]"),
            "spectrum/band_energy": Quantity(energies, "(rad/s^2)^2",
                                             "integral of the PSD over each band [left, right]"),
        },
        summary={
            "max_joint_rate": Quantity(max_rate, "rad/s", "[left, right] actuated"),
            "max_joint_accel": Quantity(max_acc, "rad/s^2", "[left, right] actuated"),
            "min_transmission": Quantity(min_trans, "1"),
            "min_serial": Quantity(float(np.min(meas["serial"])), "1"),
            "min_parallel": Quantity(float(np.min(meas["parallel"])), "1"),
        },
        attrs={"welch": {k: (v if isinstance(v, (str, int, float)) else float(v)) for k, v in info.items()}},
        json={
            "max_joint_rate_rad_s": [float(v) for v in max_rate],
            "max_joint_accel_rad_s2": [float(v) for v in max_acc],
            "min_transmission": min_trans,
            "min_serial": float(np.min(meas["serial"])),
            "min_parallel": float(np.min(meas["parallel"])),
        },
    )


WORKSPACE_GRID, WORKSPACE_GRID_RANGE = 201, (11, 2001)


def workspace_key(case: Case, o: dict) -> dict:
    """The grid of ``ik --workspace`` (its identity), checked before anything runs."""
    g = o.get("grid", WORKSPACE_GRID)
    lo, hi = WORKSPACE_GRID_RANGE
    if isinstance(g, bool) or not isinstance(g, (int, np.integer)) or not lo <= g <= hi:
        raise InputError("--grid", f"an integer from {lo} to {hi} points per axis, got {g!r}")
    return {"grid": int(g)}


@register("workspace", sections=GEOMETRY, key=workspace_key, variant=lambda key: f"grid{key['grid']}")
def run_workspace(case: Case, upstream: dict, *, grid: int = WORKSPACE_GRID) -> StageResult:
    robot = case.robot.to_core()
    reach = robot.proximal.length + robot.distal.length
    a = robot.base_offset
    xs = np.linspace(-a - reach, a + reach, grid)
    ys = np.linspace(-reach, reach, grid)
    wm = workspace_map(robot, xs, ys)
    n_reach = int(np.count_nonzero(wm["reachable"]))
    return StageResult(
        datasets={
            "workspace/x": Quantity(xs, "m"),
            "workspace/y": Quantity(ys, "m"),
            "workspace/reachable": Quantity(wm["reachable"].astype(np.uint8), "1", "1 where both legs reach (ny, nx)"),
            "workspace/serial": Quantity(wm["serial"], "1", "smaller type I figure of the legs (nan: unreachable)"),
            "workspace/parallel": Quantity(wm["parallel"], "1", "type II figure (nan: unreachable)"),
            "workspace/transmission": Quantity(wm["transmission"], "1", "inverse condition number (nan: unreachable)"),
        },
        summary={"reachable_fraction": Quantity(n_reach / wm["reachable"].size, "1")},
        json={"grid": [grid, grid], "reachable_points": n_reach,
              "x_range_m": [float(xs[0]), float(xs[-1])], "y_range_m": [float(ys[0]), float(ys[-1])]},
    )
