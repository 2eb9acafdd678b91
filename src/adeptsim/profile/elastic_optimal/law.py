"""``law: elastic_optimal``: the motion law of an optimal control problem on the elastic model.

The law is designed on the reduced elastic model of the path (:mod:`.coefficients`) by the
transcription of :mod:`.transcription` and then **judged with the full model**: the sampled
law goes through :func:`adeptsim.dynamics.simulate.simulate_cycle` (the linearised
inverse dynamics of ``adeptsim simulate``, every elastic coordinate, the same time step, the
case's damping and hold), and the peak torque that simulation finds is what must meet
``robot.motors.max_torque``.  The problem is solved with the limit lowered by
:data:`MARGIN`; if the full model's peak is above the limit (or, for ``objective: time``,
more than :data:`TARGET_BAND` below it), the limit given to the solver is rescaled by the
ratio and the problem solved again from the last solution, at most :data:`MAX_SOLVES` times.

The initial guess of ``objective: time`` is TOPP-RA's rigid time-optimal law on the same
limits (:class:`~adeptsim.profile.time_optimal.TimeOptimal`), stretched by 5 %: its duration
is the rigid bound, reported as ``rigid_bound_s``.  ``torque`` and ``energy`` keep
``profile.cycle_time`` and start from the 7th-degree law.

The law is piecewise cubic in time (the jerk is constant on each interval): a
:class:`~adeptsim.profile.base.MotionLaw` with one piece per interval, whose ``duration`` is
the cycle time.
"""

from __future__ import annotations

import numpy as np

from adeptsim.errors import InputError

from ..base import MotionLaw
from ..registry import register_law
from .coefficients import path_model
from .transcription import OBJECTIVES, SUBSTEPS, OcpFailure, OcpProblem, solve

__all__ = ["ElasticOptimal", "MARGIN", "TARGET_BAND", "MAX_SOLVES", "DEFAULT_INTERVALS", "DEFAULT_MODES",
           "DEFAULT_VIBRATION_WEIGHT"]

#: Relative margin of the first solve's torque limit below the motors' limit.
MARGIN = 0.004
#: ``objective: time`` is accepted when the full model's peak is within this fraction below the limit.
TARGET_BAND = 0.01
#: Most solves of the problem per law.
MAX_SOLVES = 4
#: Default number of shooting intervals (``profile.ocp_intervals``).
DEFAULT_INTERVALS = 150
#: Default number of modes of the reduced model (``profile.ocp_modes``).
DEFAULT_MODES = 2
#: Default weight of the modal rates in the objective (``profile.vibration_weight``;
#: :mod:`.transcription`).  Measured on ``cases/optimize/adept_6kg.yaml`` (t_f; ``fecheck``'s
#: finite-element peak torque against the limit and its residual; the 20 um band): 0 gives
#: 0.2395 s, +11 %, 28 um; 0.1 gives 0.2475 s, +4.8 %, 17 um; 0.15 gives 0.2495 s, +3.3 %,
#: 11 um; 0.2 gives 0.2516 s, +3.0 %, 7 um; 1 gives 0.284 s.
DEFAULT_VIBRATION_WEIGHT = 0.15


@register_law("elastic_optimal")
class ElasticOptimal(MotionLaw):
    """The optimal law of the elastic robot under its motor limits (module doc).

    Parameters
    ----------
    path : :class:`~adeptsim.path.CyclePath`; robot : :class:`~adeptsim.robot.Robot`;
    payload [kg]; gravity ``(2,)`` [m/s^2]; max_torque, max_speed ``(2,)`` [N m, rad/s];
    max_accel ``(2,)`` [rad/s^2] or None; damping_ratio of the elastic modes; settle_band [m],
    hold_time [s], sample_rate [Hz] of the full simulation that judges the law;
    objective : ``time`` | ``torque`` | ``energy``; cycle_time [s] (the fixed ``t_f`` of
    ``torque`` and ``energy``); max_jerk [m/s^3] along the path or None; intervals, modes and
    vibration_weight of the transcription.
    """

    parameters = ("objective", "max_jerk", "ocp_intervals", "ocp_modes", "vibration_weight")
    jump_nodes = True
    needs_motors = True

    @classmethod
    def build(cls, params, context):
        p = dict(params)
        return cls(**context.under_motors("elastic_optimal"),
                   damping_ratio=context.damping_ratio, settle_band=context.settle_band,
                   hold_time=context.hold_time, sample_rate=context.sample_rate,
                   cycle_time=context.cycle_time, objective=p.get("objective") or "time",
                   max_jerk=p.get("max_jerk"), intervals=p.get("ocp_intervals") or DEFAULT_INTERVALS,
                   modes=p.get("ocp_modes") or DEFAULT_MODES,
                   vibration_weight=DEFAULT_VIBRATION_WEIGHT if p.get("vibration_weight") is None
                   else p["vibration_weight"], progress=context.progress)

    def __init__(self, path, robot, *, payload: float, gravity, max_torque, max_speed, max_accel=None,
                 damping_ratio: float = 0.0, settle_band: float = 1e-5, hold_time: float = 0.2,
                 sample_rate: float = 20000.0, cycle_time: float | None = None, objective: str = "time",
                 max_jerk: float | None = None, intervals: int = DEFAULT_INTERVALS, modes: int = DEFAULT_MODES,
                 vibration_weight: float = 0.0, progress=None):
        from ..time_optimal import TimeOptimal

        if objective not in OBJECTIVES:
            raise InputError("objective", f"objective = {objective!r}; allowed: {', '.join(OBJECTIVES)}")
        tau_max = np.asarray(max_torque, dtype=float).reshape(2)
        self.objective = objective
        self.max_torque = tau_max
        self.max_jerk = max_jerk
        self.ocp_intervals, self.ocp_modes = int(intervals), int(modes)
        self.vibration_weight = float(vibration_weight)
        report = progress or (lambda x: None)
        # the rigid bound (and the guess): raises for limits that cannot even hold the robot
        rigid = TimeOptimal(path, robot, payload=payload, gravity=gravity, max_torque=max_torque,
                            max_speed=max_speed, max_accel=max_accel)
        report(0.05)
        self.rigid_bound = float(rigid.duration)
        self.rigid_grid = (rigid.grid_s, rigid.grid_sd)
        n_e = _n_e(robot)
        if not 1 <= self.ocp_modes <= n_e:
            raise InputError("ocp_modes", f"ocp_modes = {modes}: the elastic model of this robot has "
                             f"{n_e} modes; allowed: 1..{n_e}")
        model = path_model(path, robot, payload=payload, gravity=gravity, damping_ratio=damping_ratio,
                           n_modes=self.ocp_modes)
        self.model = model
        report(0.1)
        N = self.ocp_intervals
        t_est = self.rigid_bound if objective == "time" else float(cycle_time or self.rigid_bound)
        _check_resolved(model.frequencies_hz, t_est / (N * SUBSTEPS), N)
        eta = np.linspace(0.0, 1.0, N + 1)
        if objective == "time":
            t0 = 1.05 * self.rigid_bound
            s, s1, s2, _ = rigid.evaluate(eta)
            guess = {"t_f": t0, "s": s, "s_dot": s1 / t0, "s_ddot": s2 / t0**2}
        else:
            if cycle_time is None or cycle_time < self.rigid_bound:
                raise InputError("cycle_time", f"cycle_time = {cycle_time} s is shorter than the fastest "
                                 f"rigid cycle under these motor limits ({self.rigid_bound:.4g} s); objective "
                                 f"{objective!r} needs a cycle time of at least that")
            from ..poly7 import Poly7

            t0 = float(cycle_time)
            s, s1, s2, _ = Poly7().evaluate(eta)
            guess = {"t_f": t0, "s": s, "s_dot": s1 / t0, "s_ddot": s2 / t0**2}
        jerk_bound = None if max_jerk is None else float(max_jerk) / model.length
        factor = 1.0 - MARGIN
        self.solves: list[dict] = []
        best = None
        for attempt in range(MAX_SOLVES):
            problem = OcpProblem(torque_limit=tuple(tau_max * factor), max_speed=tuple(max_speed),
                                 max_accel=None if max_accel is None else tuple(max_accel), max_jerk=jerk_bound,
                                 objective=objective, cycle_time=cycle_time, n_intervals=N,
                                 vibration_weight=float(vibration_weight))
            try:
                sol = solve(model, problem, guess)
            except OcpFailure as exc:
                if best is not None:
                    break
                raise InputError("law", f"elastic_optimal: the optimal control problem was not solved "
                                 f"({exc}); check robot.motors and simulation.settle_band, or raise "
                                 "profile.ocp_intervals") from None
            self._set_pieces(sol)
            self.solution = sol
            full = self._judge(robot, path, payload, gravity, damping_ratio, settle_band, hold_time, sample_rate)
            ratio = float(np.max(np.asarray(full["max_torque_nm"]) / tau_max))
            self.solves.append({"limit_factor": factor, "status": sol.status, "iterations": sol.iterations,
                                "solve_time_s": sol.solve_time_s, "t_f_s": sol.t_f, "full_ratio": ratio})
            report(0.1 + 0.9 * (attempt + 1) / MAX_SOLVES)
            # keep the best solve: one that meets the limit before one that does not, then the faster
            rank = (ratio > 1.0, sol.t_f if ratio <= 1.0 else ratio)
            if best is None or rank < best[0]:
                best = (rank, sol, full, ratio, factor)
            if ratio <= 1.0 and (objective != "time" or ratio >= 1.0 - TARGET_BAND):
                break
            factor *= (1.0 - 0.5 * TARGET_BAND) / ratio
            guess = {"t_f": sol.t_f, "s": sol.s, "s_dot": sol.s_dot, "s_ddot": sol.s_ddot, "eta": sol.eta,
                     "eta_dot": sol.eta_dot, "jerk": sol.jerk}
        _, sol, full, ratio, factor = best
        if ratio > 1.0:
            raise InputError("motors.max_torque", f"elastic_optimal: no law found whose elastic peak torque "
                             f"meets max_torque = {tau_max.tolist()} N m in the full model (best: "
                             f"{np.round(full['max_torque_nm'], 3).tolist()} N m); raise profile.ocp_intervals")
        if full["settling_time_s"] != 0.0:
            raise InputError("settle_band", f"settle_band = {settle_band:g} m is below what the designed "
                             f"law reaches in the full model: its end effector is "
                             f"{full['residual_at_t_f_m']:.3g} m from the static equilibrium after t_f; allowed: a "
                             "band above that (or raise profile.ocp_intervals / profile.ocp_modes)")
        self._set_pieces(sol)
        self.solution = sol
        self.limit_factor = factor
        report(1.0)
        self.full_model = full
        self.design = {
            "design_model": "elastic",
            "objective": objective,
            "max_torque_limit_nm": tau_max.tolist(),
            "designed_max_torque_nm": sol.peak_torque.tolist(),
            "verified_max_torque_nm": [float(v) for v in full["max_torque_nm"]],
            "verified_residual_vibration_m": float(full["residual_vibration_m"]),
            "ocp_torque_limit_nm": (tau_max * factor).tolist(),
            "rigid_bound_s": self.rigid_bound,
            "solver_status": sol.status,
            "solver_iterations": int(sum(d["iterations"] for d in self.solves)),
            "solve_time_s": float(sum(d["solve_time_s"] for d in self.solves)),
            "solves": len(self.solves),
            "ocp_intervals": N,
            "ocp_modes": self.ocp_modes,
            "vibration_weight": self.vibration_weight,
        }

    def _set_pieces(self, sol) -> None:
        T = sol.t_f
        N = sol.jerk.size
        eta = np.linspace(0.0, 1.0, N + 1)
        self.duration = T
        self._pieces = [(eta[k], np.array([sol.s[k], sol.s_dot[k] * T, 0.5 * sol.s_ddot[k] * T**2,
                                           sol.jerk[k] * T**3 / 6.0])) for k in range(N)]
        self.breakpoints = eta[1:-1]
        self.__dict__.pop("_derivative_cache", None)

    def _judge(self, robot, path, payload, gravity, damping_ratio, settle_band, hold_time, sample_rate) -> dict:
        """The full linearised elastic simulation of the current law (``adeptsim simulate``)."""
        from adeptsim.dynamics.simulate import simulate_cycle
        from adeptsim.trajectory import sample_trajectory

        traj = sample_trajectory(path, self, self.duration, sample_rate)
        res = simulate_cycle(robot, traj, payload=payload, gravity=gravity, hold_time=hold_time,
                             damping_ratio=damping_ratio, settle_band=settle_band, dt=1.0 / sample_rate)
        m = dict(res.metrics)
        m["residual_at_t_f_m"] = float(np.linalg.norm(res.X_actual[res.i_f] - res.X_static))
        m["t"], m["tau"] = res.t[: res.i_f + 1], res.tau[: res.i_f + 1]
        return m

    def design_arrays(self) -> dict[str, tuple[np.ndarray, str, str]]:
        """What the profile artefact keeps of the design: ``name -> (array, unit, description)``."""
        sol = self.solution
        N = sol.jerk.size
        t = np.linspace(0.0, sol.t_f, N + 1)
        return {
            "t": (t, "s", "nodes of the optimal control problem"),
            "s": (sol.s, "1", "normalised arc length at the nodes"),
            "s_dot": (sol.s_dot, "1/s", "ds/dt at the nodes"),
            "s_ddot": (sol.s_ddot, "1/s^2", "d2s/dt2 at the nodes"),
            "jerk": (sol.jerk, "1/s^3", "d3s/dt3 on each interval (the control)"),
            "eta": (sol.eta, "kg^0.5 m", "modal coordinates of the reduced model"),
            "torque": (sol.torque, "N m", "elastic torque predicted by the reduced model (eq. 2.50)"),
            "rigid_torque": (sol.rigid_torque, "N m", "rigid torque of the same motion"),
            "max_torque": (self.max_torque, "N m", "motor limits"),
            "verified_t": (self.full_model["t"], "s", "time of the full elastic simulation that judged the law"),
            "verified_torque": (self.full_model["tau"], "N m", "torques of the full elastic simulation (simulate)"),
            "rigid_limit_s": (self.rigid_grid[0], "1", "grid of TOPP-RA's rigid time-optimal profile"),
            "rigid_limit_s_dot": (self.rigid_grid[1], "1/s", "ds/dt of TOPP-RA's rigid time-optimal profile"),
        }


#: Largest ``omega h`` of an RK4 sub-step for a kept mode (RK4 is stable up to 2.78; at 1 its
#: phase error is 0.7 % per step).
MAX_OMEGA_H = 1.0


def _check_resolved(frequencies_hz, h: float, n_intervals: int) -> None:
    """Refuse modes the explicit RK4 steps of the transcription cannot integrate."""
    wh = 2 * np.pi * np.asarray(frequencies_hz) * h
    bad = np.nonzero(wh > MAX_OMEGA_H)[0]
    if bad.size:
        k = int(bad[0])
        need = int(np.ceil(n_intervals * wh[-1] / MAX_OMEGA_H))
        raise InputError("ocp_modes", f"ocp_modes = {len(wh)}: mode {k + 1} ({frequencies_hz[k]:.4g} Hz) "
                         f"is too fast for {n_intervals} intervals (omega h = {wh[k]:.3g} > {MAX_OMEGA_H:g}); "
                         f"allowed: ocp_modes <= {k}, or ocp_intervals >= {need}")


def _n_e(robot) -> int:
    from adeptsim.model.mechanism import build_mechanism

    return int(build_mechanism(robot).n_e)
