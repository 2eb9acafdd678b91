"""Stage ``loop``: the linear analysis of the sampled joint loop of the case's ``control``
section at poses (:mod:`adeptsim.control.linear`, python-control; docs/control.md).

At each pose (the pick pose by default, end-effector points given with ``--point``, or ``N``
poses evenly spaced in time along the trajectory of the ``ik`` artefact with ``--along``): per
motor the loop gain with the other loop closed, its gain and phase margins and crossovers, the
Bode diagram; the closed-loop poles of the whole sampled loop (both motors, every mode) and the
verdict ``closed_loop_stable`` (``max |z| < 1``); the step response of the joints and the end
effector to a step of each motor's reference.  With lightly damped modes the classical margins
can disagree with the poles (a loop crossing 0 dB at a resonance, or conditionally stable):
stability is the poles' verdict.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..artifacts import Quantity, StageResult
from ..errors import InputError, ReachError
from ..spec import Case
from .registry import register
from .. import binding
from ..canonical import jsonable
from .track_stage import require_control, why_unstable

SECTIONS = ("robot", "gravity", "payload", "path", "sampling", "simulation", "control")
MAX_POSES = 50
#: Bode diagram: frequencies per decade, from BODE_LOW_HZ to the Nyquist frequency.
BODE_PER_DECADE, BODE_LOW_HZ = 200, 0.1
#: Step response: amplitude [rad] of the reference step and its duration [s].
STEP_RAD, STEP_S = 1e-3, 0.25


def loop_key(case: Case, o: dict) -> dict:
    """The poses of ``loop`` (its identity and JSON): ``{"poses": "pick"}``, the points given, or
    ``{"along": N}``; checked here, before anything runs."""
    require_control(case, "loop")
    points, along = o.get("points"), o.get("along")
    if points and along is not None:
        raise InputError("--point/--along", "give at most one of --point and --along")
    if along is not None:
        if isinstance(along, bool) or not isinstance(along, (int, np.integer)) or not 1 <= along <= MAX_POSES:
            raise InputError("--along", f"a number of poses from 1 to {MAX_POSES}, got {along!r}")
        return {"along": int(along)}
    if points:
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
            raise InputError("--point", f"points X,Y [m], got {points!r}")
        if pts.shape[0] > MAX_POSES:
            raise InputError("--point", f"at most {MAX_POSES} points, got {pts.shape[0]}")
        return {"points": pts.tolist()}
    return {"poses": "pick"}


def _poses(case: Case, key: dict, upstream: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times (NaN for points) [s], end-effector points ``(m, 2)`` [m] and actuated angles ``(m, 2)`` [rad]."""
    from ..kinematics import igm
    from .modal_stage import check_points

    robot = case.robot.to_core()
    if "along" in key:
        ik = upstream["ik"]
        t, q, qp = (np.asarray(ik[f"motion/{k}"]) for k in ("t", "q_a", "q_p"))
        idx = np.unique(np.round(np.linspace(0, t.size - 1, key["along"])).astype(int))
        return t[idx], qp[idx, 6:8], q[idx]
    pts = np.asarray(key["points"], dtype=float) if "points" in key else np.asarray([case.path.pick], dtype=float)
    try:
        check_points(robot, pts, case.ik.singularity_margin if "points" in key else 0.0)
    except ReachError as exc:
        raise InputError("--point" if "points" in key else "path.pick", str(exc)) from None
    q = np.atleast_2d(igm(robot, pts))[:, [0, 2]]
    return np.full(pts.shape[0], np.nan), pts, q


def _finite(a: np.ndarray) -> np.ndarray:
    """``a`` with its non-finite values (an unstable response past overflow) as NaN."""
    a = np.array(a, dtype=float)
    a[~np.isfinite(a)] = np.nan
    return a


def bode(L, rate_hz: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frequencies [Hz] up to the Nyquist frequency, magnitude [dB] and unwrapped phase [deg] of
    the discrete loop gain ``L``."""
    f_n = 0.5 * rate_hz
    f = np.logspace(np.log10(BODE_LOW_HZ), np.log10(f_n), int(BODE_PER_DECADE * np.log10(f_n / BODE_LOW_HZ)) + 1)
    z = np.exp(1j * 2 * np.pi * f / rate_hz)
    h = np.asarray(L(z), dtype=complex).reshape(-1)
    mag = 20.0 * np.log10(np.maximum(np.abs(h), 1e-300))
    phase = np.degrees(np.unwrap(np.angle(h)))
    return f, mag, phase


@register("loop", sections=SECTIONS, upstream=(), key=loop_key, option_upstream={"along": ("ik",)})
def run_loop(case: Case, upstream: dict, *, points: list | None = None, along: int | None = None,
             progress=None, log=None) -> StageResult:
    """The analysis at the poses (module docstring)."""
    key = loop_key(case, {"points": points, "along": along})
    ctl, loop = binding.controller(case), binding.servo_loop(case)
    t, X, Q = _poses(case, key, upstream)
    m = Q.shape[0]
    out = {k: np.full((m, 2), np.nan) for k in ("gm", "pm", "wg", "wp", "sm")}
    stable, rho, poles, bodes, steps = np.zeros(m, bool), np.zeros(m), [], [], []
    n_step = round(STEP_S * loop.rate_hz) + 1
    poses_json = {}
    for k in range(m):
        la = binding.loop_analysis(case, Q[k], ctl, loop)
        out["gm"][k], out["pm"][k] = la.gain_margin_db, la.phase_margin_deg
        out["wg"][k], out["wp"][k], out["sm"][k] = la.gain_crossover_hz, la.phase_crossover_hz, la.stability_margin
        stable[k], rho[k] = la.stable, la.spectral_radius
        poles.append(la.poles)
        bodes.append([bode(la.loop[i], loop.rate_hz) for i in range(2)])
        with warnings.catch_warnings(), np.errstate(all="ignore"):  # an unstable loop's response overflows
            warnings.simplefilter("ignore", RuntimeWarning)
            st = [la.step(i, n_step, amplitude=STEP_RAD) for i in range(2)]
        steps.append([(tt, _finite(q), _finite(x)) for tt, q, x in st])
        order = np.argsort(-np.abs(la.poles))
        poses_json[f"pose_{k}"] = {
            "X_m": X[k].tolist(), "q_a_rad": Q[k].tolist(),
            **({} if np.isnan(t[k]) else {"t_s": float(t[k])}),
            "gain_margin_db": la.gain_margin_db.tolist(), "phase_margin_deg": la.phase_margin_deg.tolist(),
            "gain_crossover_hz": la.gain_crossover_hz.tolist(), "phase_crossover_hz": la.phase_crossover_hz.tolist(),
            "stability_margin": la.stability_margin.tolist(),
            "closed_loop_stable": bool(la.stable), "spectral_radius": float(la.spectral_radius),
            "closed_loop_poles": [[float(p.real), float(p.imag)] for p in la.poles[order]],
        }
        if progress is not None:
            progress((k + 1) / m)
    n_p = max(p.size for p in poles)
    P = np.full((m, n_p), np.nan + 1j * np.nan)
    for k, p in enumerate(poles):
        P[k, : p.size] = p[np.argsort(-np.abs(p))]
    f = bodes[0][0][0]
    ds = {
        "poses/t": Quantity(t, "s", "time of the pose along the trajectory (NaN: a point given)"),
        "poses/X": Quantity(X, "m", "end-effector point"),
        "poses/q_a": Quantity(Q, "rad", "actuated angles (q11, q21)"),
        "margins/gain_margin_db": Quantity(out["gm"], "dB", "per pose and motor (inf: no phase crossover)"),
        "margins/phase_margin_deg": Quantity(out["pm"], "deg", "per pose and motor (inf: no gain crossover)"),
        "margins/gain_crossover_hz": Quantity(out["wg"], "Hz"),
        "margins/phase_crossover_hz": Quantity(out["wp"], "Hz"),
        "margins/stability_margin": Quantity(out["sm"], "1", "least distance of L_i to -1"),
        "poles/real": Quantity(P.real, "1", "closed-loop poles z, by decreasing |z| (NaN pads)"),
        "poles/imag": Quantity(P.imag, "1"),
        "poles/stable": Quantity(stable.astype(np.uint8), "1", "1: max |z| < 1"),
        "poles/spectral_radius": Quantity(rho, "1", "max |z|"),
        "bode/f": Quantity(f, "Hz", "up to the Nyquist frequency"),
        "bode/magnitude_db": Quantity(np.array([[b[i][1] for i in range(2)] for b in bodes]), "dB",
                                      "(pose, motor, f): loop gain L_i, the other loop closed"),
        "bode/phase_deg": Quantity(np.array([[b[i][2] for i in range(2)] for b in bodes]), "deg"),
        "step/t": Quantity(steps[0][0][0], "s", "servo instants"),
        "step/q_a": Quantity(np.array([[s[i][1] for i in range(2)] for s in steps]), "rad",
                             f"(pose, motor stepped, t, joint): deviation after a {STEP_RAD:g} rad reference step"),
        "step/X": Quantity(np.array([[s[i][2] for i in range(2)] for s in steps]), "m",
                           "(pose, motor stepped, t, axis): end-effector deviation"),
    }
    js = {"poses": key.get("poses", "along" if "along" in key else "points"), "n_poses": m,
          "closed_loop_stable": bool(np.all(stable)), "max_spectral_radius": float(np.max(rho)),
          "servo_rate_hz": float(loop.rate_hz), "delay_samples": int(loop.delay),
          "rotor_inertia_kg_m2": loop.rotor.tolist(), "controller": ctl.name, **poses_json}
    if not np.all(stable) and log is not None:
        bad = int(np.sum(~stable))
        log(f"loop: the closed loop is UNSTABLE at {bad} of {m} pose{'s' if m != 1 else ''} (max |z| = "
            f"{np.max(rho):.6g}); " + why_unstable(float(np.max(rho)), loop.rotor, case.simulation.damping_ratio))
    summary = {"closed_loop_stable": Quantity(int(np.all(stable)), "1"),
               "max_spectral_radius": Quantity(float(np.max(rho)), "1")}
    attrs = {"step_amplitude_rad": STEP_RAD, "rate_hz": float(loop.rate_hz)}
    return StageResult(datasets=ds, summary=summary, json=jsonable(js), attrs=attrs)
