"""Replay of a ``simulate`` artefact's actuated angles in the FE five-bar.

The AMM's perfect joint controller imposes ``q_a(t)`` (the rigid inverse kinematics of the
desired trajectory).  The same ``q_a(t)``, interpolated by cubic Hermite splines through the
artefact's samples of ``q_a`` and ``qd_a``, is imposed on the motors of the FE model of
:mod:`adeptsim.fe.model`, started from its static equilibrium under gravity at ``q_a(0)``
(the AMM's initial state) and integrated by Exudyn's implicit generalized-alpha scheme
(index-3 constraints, spectral radius :data:`SPECTRAL_RADIUS`) with the step of the
artefact unless told otherwise.  The FE histories are sampled at the artefact's times and
reduced to the AMM's metrics with the same definitions (``docs/metrics.md``): peak torque
per motor over the record, RMS end-effector acceleration error over the cycle, residual
vibration ``max |X - X_static|`` over the hold (``X_static``: the FE static equilibrium at
the place pose, from a second FE model built there) and the maximum deviation from the place
point in the hold.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from adeptsim.errors import AdeptError
from adeptsim.fe.model import FiveBarFE, build_fe
from adeptsim.robot import Robot

__all__ = ["FEReplay", "replay", "static_state", "SPECTRAL_RADIUS", "motor_torques"]

#: Spectral radius at infinity of the generalized-alpha scheme: a little numerical damping of
#: the element-scale modes (tens of kHz) that an index-3 scheme needs; at the robot's modes
#: (``omega dt`` < 0.2) its damping is negligible (checked by halving the step, docs/fe_check.md).
SPECTRAL_RADIUS = 0.9


@dataclass(frozen=True)
class FEReplay:
    """FE histories on the artefact's time grid ``t (n,)`` [s].

    tau ``(n, 2)`` [N m] motor torques; X, V, A ``(n, 2)`` end-effector position [m],
    velocity [m/s], acceleration [m/s^2]; X_static ``(2,)`` [m] static equilibrium at the
    place pose; X_start ``(2,)`` [m] at the pick pose.
    """

    t: np.ndarray
    tau: np.ndarray
    X: np.ndarray
    V: np.ndarray
    A: np.ndarray
    X_static: np.ndarray
    X_start: np.ndarray
    n_elements: int
    dt: float


def _settings(exu, *, end_time: float = 1.0, n_steps: int = 1, relative_tolerance: float = 1e-7):
    s = exu.SimulationSettings()
    s.solution.file.write = False
    s.solution.sensors.writePeriod = 0.0
    s.show.computationTime = False
    s.show.statistics = False
    s.staticSolver.verboseMode = 0
    s.timeIntegration.verboseMode = 0
    s.staticSolver.newton.relativeTolerance = 1e-7   # the round-off floor of the residual is ~3e-8
    s.staticSolver.newton.absoluteTolerance = 1e-8
    s.staticSolver.numberOfLoadSteps = 1
    s.timeIntegration.endTime = float(end_time)
    s.timeIntegration.numberOfSteps = int(n_steps)
    s.timeIntegration.generalizedAlpha.spectralRadius = SPECTRAL_RADIUS
    s.timeIntegration.newton.relativeTolerance = float(relative_tolerance)
    s.timeIntegration.newton.absoluteTolerance = 1e-8
    s.timeIntegration.newton.useModifiedNewton = False
    s.timeIntegration.adaptiveStep = False
    return s


@contextmanager
def _quiet(exu):
    """Keep Exudyn's solver banners off stdout (``--json`` prints one object there)."""
    before = exu.config.printToConsole
    exu.config.printToConsole = False
    try:
        yield
    finally:
        exu.config.printToConsole = before


def static_state(fe: FiveBarFE) -> None:
    """Solve the static equilibrium of ``fe`` (motors at ``drive`` at t = 0) and make it the initial state."""
    import exudyn as exu

    mbs = fe.mbs
    with _quiet(exu):
        try:
            ok = mbs.SolveStatic(_settings(exu))
        except getattr(exu, "SolverError", RuntimeError):
            ok = False
    if not ok:
        raise AdeptError("fecheck: the FE static equilibrium did not converge (Newton, Exudyn static solver)")
    state = mbs.systemData.GetSystemState(exu.ConfigurationType.Current)
    mbs.systemData.SetSystemState(state, exu.ConfigurationType.Initial)


def node_position(fe: FiveBarFE, node: int) -> np.ndarray:
    """Current position ``(2,)`` [m] of a node."""
    import exudyn as exu

    return np.asarray(fe.mbs.GetNodeOutput(node, exu.OutputVariableType.Position))[:2]


def motor_torques(q: np.ndarray, lam_x: np.ndarray, lam_y: np.ndarray) -> np.ndarray:
    """Motor torque [N m] from the multipliers of the slope constraints ``x' = cos q``, ``y' = sin q``.

    Exudyn's constraint force acts on the constrained coordinate with the sign of ``-lambda``
    (its equations of motion read ``M qdd = Q - C_q^T lambda`` for ``C = q_1 - offset``); the
    generalised force the constraint applies to the slope is ``-lambda``, whose virtual work
    for ``d(x', y') = (-sin q, cos q) dq`` is the torque the motor delivers.
    """
    return -(-np.sin(q) * lam_x + np.cos(q) * lam_y)


def replay(robot: Robot, t: np.ndarray, q_a: np.ndarray, qd_a: np.ndarray, *, X_pick, X_place,
           payload: float, gravity, n_elements: int = 8, dt: float | None = None, progress=None,
           proximal_axial_factor: float = 1.0) -> FEReplay:
    """Impose ``q_a(t)`` on the FE model and return its histories on the grid ``t`` (module docstring).

    ``proximal_axial_factor`` > 1 stiffens the proximal links axially (a diagnostic,
    :func:`~adeptsim.fe.model.build_fe`); the Newton tolerance of the time steps is then
    1e-6 instead of 1e-7, above the round-off floor of the stiffer residual (1.6e-7 measured
    with a factor of 100; the physical model gives the same torques to 1e-12 with either).
    """
    import exudyn as exu
    from exudyn import itemInterface as ii
    from scipy.interpolate import CubicHermiteSpline

    t = np.asarray(t, dtype=float)
    # a repeated time marks a jump of the acceleration (q_a, qd_a are continuous there): keep one
    keep = np.concatenate([[True], np.diff(t) > 0])
    spline = CubicHermiteSpline(t[keep], np.asarray(q_a)[keep], np.asarray(qd_a)[keep], axis=0)
    # static equilibrium at the place pose: a second model built there
    stiff = dict(proximal_axial_factor=float(proximal_axial_factor))
    place = build_fe(robot, X_place, n_elements=n_elements, payload=payload, gravity=gravity, **stiff)
    q_end = np.asarray(q_a[-1], dtype=float)
    place.drive["q_a"] = lambda _t: q_end
    static_state(place)
    X_static = node_position(place, place.end_effector_node())

    fe = build_fe(robot, X_pick, n_elements=n_elements, payload=payload, gravity=gravity, **stiff)
    q0 = np.asarray(q_a[0], dtype=float)
    fe.drive["q_a"] = lambda _t: q0
    static_state(fe)
    X_start = node_position(fe, fe.end_effector_node())
    t_end = float(t[-1])
    fe.drive["q_a"] = lambda tt: spline(min(max(tt, 0.0), t_end))
    mbs = fe.mbs
    state = mbs.systemData.GetSystemState(exu.ConfigurationType.Initial)   # Assemble() below resets it
    ee = fe.end_effector_node()
    sens = {
        "X": mbs.AddSensor(ii.SensorNode(nodeNumber=ee, outputVariableType=exu.OutputVariableType.Position, storeInternal=True)),
        "V": mbs.AddSensor(ii.SensorNode(nodeNumber=ee, outputVariableType=exu.OutputVariableType.Velocity, storeInternal=True)),
        "A": mbs.AddSensor(ii.SensorNode(nodeNumber=ee, outputVariableType=exu.OutputVariableType.Acceleration, storeInternal=True)),
    }
    for leg, (cx, cy) in enumerate(fe.motor_constraints):
        for c, obj in (("x", cx), ("y", cy)):
            sens[f"l{c}{leg}"] = mbs.AddSensor(ii.SensorObject(objectNumber=obj, storeInternal=True,
                                                                outputVariableType=exu.OutputVariableType.Force))
    mbs.Assemble()
    h = float(np.median(np.diff(t[keep]))) if dt is None else float(dt)
    n_steps = int(round(t_end / h))
    settings = _settings(exu, end_time=t_end, n_steps=n_steps,
                         relative_tolerance=1e-7 if proximal_axial_factor == 1.0 else 1e-6)
    if progress is not None:
        def pre(mbs_, tt):
            progress(tt / t_end)
            return True
        mbs.SetPreStepUserFunction(pre)
    mbs.systemData.SetSystemState(state, exu.ConfigurationType.Initial)
    with _quiet(exu):
        try:
            ok = mbs.SolveDynamic(settings)
        except getattr(exu, "SolverError", RuntimeError):
            ok = False
    if not ok:
        raise AdeptError("fecheck: the FE time integration did not converge; try a smaller --dt")

    def get(name):
        data = np.asarray(mbs.GetSensorStoredData(sens[name]))
        return data[:, 0], data[:, 1:]

    ts, X = get("X")
    out = {"X": X[:, :2]}
    for k in ("V", "A"):
        out[k] = get(k)[1][:, :2]
    lam = {k: get(k)[1][:, 0] for k in ("lx0", "ly0", "lx1", "ly1")}
    q_s = spline(np.clip(ts, 0.0, t_end))
    tau = np.column_stack([motor_torques(q_s[:, leg], lam[f"lx{leg}"], lam[f"ly{leg}"]) for leg in (0, 1)])

    def resample(v):
        return np.column_stack([np.interp(t, ts, v[:, j]) for j in range(v.shape[1])])

    return FEReplay(t=t, tau=resample(tau), X=resample(out["X"]), V=resample(out["V"]), A=resample(out["A"]),
                    X_static=X_static, X_start=X_start, n_elements=int(n_elements), dt=h)
