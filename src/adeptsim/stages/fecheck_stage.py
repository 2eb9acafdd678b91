"""Stage ``fecheck``: the assumed-modes model against an independent FE model.

Two modes, both on the Exudyn model of :mod:`adeptsim.fe` (optional extra ``adeptsim[fe]``):

* ``points``: locked-motor natural frequencies at end-effector points, FE next to the AMM's
  (:func:`adeptsim.model.modal.mode_shapes` of the case's robot), each mode labelled
  (proximal bending, distal bending, axial) by its strain energy in both models;
* ``replay`` (no points): the actuated angles of the case's ``simulate`` artefact imposed on
  the FE model; peak torque per motor, residual vibration about the static equilibrium,
  maximum deviation in the hold and RMS acceleration error side by side (``fe_`` / ``amm_``
  keys) and the relative differences (``rel_``), with the histories stored for the figure.
  ``nonlinear``: the AMM side is the nonlinear formulation (``simulate --nonlinear``, computed
  here from the ``profile`` artefact; the imposed ``q_a(t)`` is the same), which keeps the
  gyroscopic terms that the geometrically exact FE model has (``docs/convergence.md``).
"""

from __future__ import annotations

import numpy as np

from ..artifacts import Quantity, StageResult
from ..errors import InputError
from ..canonical import digest
from .registry import register
from ..spec import Case
from .simulate_stage import SECTIONS

N_FREQ = 6
DEFAULT_ELEMENTS = 8


def fecheck_key(case: Case, o: dict) -> dict:
    """Resolved result-changing options: the mode, the points, elements per link, time step."""
    ne = int(o.get("n_elements") or DEFAULT_ELEMENTS)
    if o.get("points") is not None:
        pts = [list(map(float, p)) for p in np.atleast_2d(np.asarray(o["points"], dtype=float))]
        m = case.payload if o.get("payload") is None else float(o["payload"])
        return {"mode": "points", "points": pts, "n_elements": ne, "payload": m}
    key = {"mode": "replay", "n_elements": ne, "dt": None if o.get("dt") is None else float(o["dt"])}
    if o.get("nonlinear"):
        key["amm_formulation"] = "nonlinear"     # only when asked: the default replay keeps its identity
    return key


def fecheck_variant(key: dict) -> str:
    return f"{key['mode']}-{key['n_elements']}el-{digest(key, 8)}"


def amm_labels(mech, shapes: np.ndarray) -> tuple[list[str], np.ndarray]:
    """Strain-energy label of each AMM mode (columns of ``shapes`` ``(n_e, k)``), as :func:`adeptsim.fe.modal.classify`."""
    from ..fe.modal import CLASSES

    K = np.asarray(mech.stiffness)
    e = shapes * (K @ shapes)                    # K is block diagonal per link and family
    shares = np.zeros((shapes.shape[1], 3))
    na = mech.distal.n_axial
    for name, s in mech.e_slices.items():
        if name[1] == "1":
            shares[:, 0] += e[s].sum(axis=0)     # proximal: bending only (eq. 2.4)
        else:
            shares[:, 2] += e[s.start:s.start + na].sum(axis=0)
            shares[:, 1] += e[s.start + na:s.stop].sum(axis=0)
    shares /= np.maximum(shares.sum(axis=1, keepdims=True), 1e-300)
    return [CLASSES[int(k)] for k in np.argmax(shares, axis=1)], shares


def _points(case: Case, pts, n_elements: int, payload) -> StageResult:
    from ..fe.model import build_fe
    from ..fe.modal import fe_modes
    from ..model.mechanism import build_mechanism
    from ..model.modal import mode_shapes
    from .modal_stage import check_points

    robot = case.robot.to_core()
    m = case.payload if payload is None else float(payload)
    pts = np.atleast_2d(np.asarray(pts, dtype=float))
    check_points(robot, pts, case.ik.singularity_margin)
    mech = build_mechanism(robot)
    k_amm = min(N_FREQ, mech.n_e)
    f_fe = np.zeros((len(pts), N_FREQ))
    f_amm = np.full((len(pts), N_FREQ), np.nan)
    rows = []
    for i, X in enumerate(pts):
        res = fe_modes(build_fe(robot, X, n_elements=n_elements, payload=m), robot, N_FREQ)
        ms = mode_shapes(robot, X, m, k_amm)
        lab, _ = amm_labels(mech, ms.shapes)
        f_fe[i] = res["frequencies_hz"]
        f_amm[i, :k_amm] = ms.frequencies
        rows.append({"point": X.tolist(), "fe_frequencies_hz": f_fe[i].tolist(), "fe_modes": res["labels"],
                     "amm_frequencies_hz": [float(v) for v in ms.frequencies], "amm_modes": lab,
                     "rel_diff": [float(a / b - 1) for a, b in zip(ms.frequencies, f_fe[i])]})
    ds = {"points/position": Quantity(pts, "m"),
          "points/fe_frequencies": Quantity(f_fe, "Hz", "(npts, k) FE, lowest first"),
          "points/amm_frequencies": Quantity(f_amm, "Hz", "(npts, k) AMM, lowest first; NaN beyond n_e")}
    out = {"mode": "points", "n_elements": n_elements, "payload_kg": m,
           "distal_bending_modes": robot.distal.n_bending_modes, "points": rows,
           "max_abs_rel_diff_first4": float(np.nanmax(np.abs(f_amm[:, :4] / f_fe[:, :4] - 1)))}
    return StageResult(datasets=ds, summary={"payload": Quantity(m, "kg")}, json=out)


def compare(sim, rep, i_f: int) -> dict:
    """The side-by-side metrics of the AMM (``sim``: simulate datasets) and the FE replay ``rep``."""
    t = rep.t
    settle = np.arange(i_f + 1, t.size)
    amm_tau, amm_X, amm_A = sim["sim/tau"], sim["sim/X_actual"], sim["sim/A_actual"]
    A_des, X_des = sim["sim/A_desired"], sim["sim/X_desired"]
    X_place = X_des[i_f]

    def metrics(tau, X, A, X_static):
        cyc = slice(0, i_f + 1)
        hold = settle if settle.size else slice(0, 0)
        return {
            "peak_torque_nm": [float(v) for v in np.max(np.abs(tau), axis=0)],
            "residual_vibration_m": float(np.max(np.linalg.norm(X[hold] - X_static, axis=1))) if settle.size else None,
            "hold_max_deviation_m": float(np.max(np.linalg.norm(X[hold] - X_place, axis=1))) if settle.size else None,
            "rms_accel_error_m_s2": float(np.sqrt(np.mean(np.sum((A[cyc] - A_des[cyc]) ** 2, axis=1)))),
            "static_offset_m": float(np.linalg.norm(X_static - X_place)),
        }

    fe = metrics(rep.tau, rep.X, rep.A, rep.X_static)
    amm = metrics(amm_tau, amm_X, amm_A, sim["sim/X_static"])
    out = {f"fe_{k}": v for k, v in fe.items()}
    out.update({f"amm_{k}": v for k, v in amm.items()})

    def rel(a, b):
        return None if a is None or b is None or b == 0 else float(a / b - 1)

    out["rel_peak_torque"] = [rel(a, b) for a, b in zip(amm["peak_torque_nm"], fe["peak_torque_nm"])]
    for name, k in (("residual_vibration", "residual_vibration_m"), ("hold_max_deviation", "hold_max_deviation_m"),
                    ("rms_accel_error", "rms_accel_error_m_s2")):
        out[f"rel_{name}"] = rel(amm[k], fe[k])
    return out


def _nonlinear_amm(case: Case, profile, sim) -> dict:
    """The AMM side in the nonlinear formulation (``simulate --nonlinear``) on the artefact's grid.

    The imposed motion ``q_a(t)`` is the rigid inverse kinematics of the desired trajectory
    and so the same for both formulations; only the AMM's response changes (checked)."""
    from ..binding import simulate
    from ..errors import AdeptError
    from .ik_stage import _Traj

    res = simulate(case, _Traj(profile), nonlinear=True)
    if not (res.t.shape == sim["sim/t"].shape and np.allclose(res.t, sim["sim/t"], rtol=0, atol=1e-12)
            and np.allclose(res.q_a, sim["sim/q_a"], rtol=0, atol=1e-12)):
        raise AdeptError("fecheck --nonlinear: the nonlinear run's time grid or q_a(t) differs from the simulate "
                         "artefact's; re-run `adeptsim simulate` for this case")
    out = {f"sim/{k}": getattr(res, k) for k in ("t", "q_a", "qd_a", "tau", "X_actual", "A_actual", "A_desired",
                                                   "X_desired", "X_static")}
    return out


def _replay(case: Case, sim, n_elements: int, dt, progress, profile=None) -> StageResult:
    from ..fe.replay import replay

    robot = case.robot.to_core()
    i_f = int(sim.attrs["i_f"])
    t = sim["sim/t"]
    X_des = sim["sim/X_desired"]
    formulation = sim.attrs.get("formulation", "linearised")
    if isinstance(formulation, bytes):
        formulation = formulation.decode()
    q_a, qd_a = sim["sim/q_a"], sim["sim/qd_a"]     # the FE replays the artefact's q_a(t) in either case
    if profile is not None:                          # the AMM side only (before the long FE run)
        sim, formulation = _nonlinear_amm(case, profile, sim), "nonlinear"
    rep = replay(robot, t, q_a, qd_a, X_pick=X_des[0], X_place=X_des[i_f],
                 payload=case.payload, gravity=case.gravity, n_elements=n_elements, dt=dt, progress=progress)
    out = {"mode": "replay", "n_elements": n_elements, "dt_s": rep.dt,
           "distal_bending_modes": robot.distal.n_bending_modes, "amm_formulation": str(formulation)}
    out.update(compare(sim, rep, i_f))
    ds = {
        "replay/t": Quantity(t, "s"),
        "replay/fe_tau": Quantity(rep.tau, "N m", "FE motor torques"),
        "replay/amm_tau": Quantity(sim["sim/tau"], "N m", f"AMM motor torques ({formulation})"),
        "replay/fe_X": Quantity(rep.X, "m", "FE end-effector position"),
        "replay/amm_X": Quantity(sim["sim/X_actual"], "m", "AMM end-effector position"),
        "replay/X_desired": Quantity(X_des, "m"),
        "replay/fe_A": Quantity(rep.A, "m/s^2", "FE end-effector acceleration"),
        "replay/fe_X_static": Quantity(rep.X_static, "m", "FE static equilibrium at the place pose"),
        "replay/amm_X_static": Quantity(sim["sim/X_static"], "m", "AMM static equilibrium at the place pose"),
    }
    return StageResult(datasets=ds, json=out, attrs={"i_f": i_f})


@register("fecheck", sections=SECTIONS, key=fecheck_key,
          option_upstream={"replay": ("simulate",), "nonlinear": ("profile",)}, variant=fecheck_variant)
def run_fecheck(case: Case, upstream: dict, *, points=None, payload=None, n_elements: int = DEFAULT_ELEMENTS,
                dt: float | None = None, replay: bool = False, nonlinear: bool = False, progress=None) -> StageResult:
    """``points`` (k, 2) [m]: FE and AMM frequencies there; else (``replay``) the time-domain comparison,
    with ``nonlinear`` against the nonlinear AMM (``simulate --nonlinear``) instead of the artefact's."""
    from ..fe import require_exudyn

    require_exudyn()
    ne = int(n_elements)
    if not 1 <= ne <= 64:
        raise InputError("--elements", f"elements per link must be 1..64, got {n_elements!r}")
    if points is not None:
        return _points(case, points, ne, payload)
    if dt is not None and not dt > 0:
        raise InputError("--dt", f"must be > 0 s, got {dt!r}")
    return _replay(case, upstream["simulate"], ne, dt, progress, upstream["profile"] if nonlinear else None)
