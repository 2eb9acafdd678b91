"""Stage ``modal``: natural frequencies of the elastic five-bar at points, on a workspace
grid, or along the trajectory of the ``ik`` artefact (section 2.3; figures 2.10-2.13, 4.2, 4.9).

The lowest ``N_FREQ`` = 3 frequencies by default (the thesis's tables and figures); the option
``n_modes`` (``modal --frequencies N``, 1 to the model's ``n_e``) reports more, e.g. four to
compare with ``fecheck --point`` once the distal links bend.  Only a non-default
count enters the artefact's identity, so the default artefacts keep their names."""

from __future__ import annotations

import numpy as np

from ..artifacts import Quantity, StageResult
from ..errors import InputError, ReachError
from ..kinematics import igm, singularity_measures
from ..model.modal import frequencies, static_deflection
from ..canonical import digest
from .registry import register
from ..spec import Case

N_FREQ = 3


def check_points(robot, points: np.ndarray, margin: float) -> None:
    """Refuse points out of reach or within ``margin`` of a serial/parallel singularity."""
    for k, X in enumerate(points):
        where = f"--point {X[0]:g},{X[1]:g}"
        try:
            q = igm(robot, X)
        except ReachError as exc:
            raise ReachError(f"{where}: outside the workspace ({exc})") from None
        m = singularity_measures(robot, q)
        if np.min(m["serial"]) < margin:
            raise ReachError(f"{where}: at a serial singularity (type I, |sin(q_i2 - q_i1)| = "
                             f"{np.min(m['serial']):.3g} < margin {margin:g}, ik.singularity_margin)")
        if m["parallel"] < margin:
            raise ReachError(f"{where}: at a parallel singularity (type II, |sin(q12 - q22)| = "
                             f"{float(m['parallel']):.3g} < margin {margin:g}, ik.singularity_margin)")


def _band(f: np.ndarray) -> list:
    """[min, max, mean, half range] of each column, ignoring NaN."""
    return [[float(np.nanmin(c)), float(np.nanmax(c)), float(np.nanmean(c)),
             float(0.5 * (np.nanmax(c) - np.nanmin(c)))] for c in f.T]


#: Bounds of the options: the tool mass has the range of the case's payload; a load beyond
#: MAX_LOAD_N [N] is far outside the linear static model; at most MAX_POINTS points.
MAX_PAYLOAD_KG, MAX_LOAD_N, MAX_POINTS, GRID_RANGE = 1000.0, 1.0e6, 10_000, (2, 1000)


def _numbers(value, shape_text: str, flag: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(flag, f"{value!r} is not {shape_text}") from None
    if not np.all(np.isfinite(arr)):
        raise InputError(flag, f"{arr.tolist()}: every value must be a finite number")
    return arr


def modal_key(case: Case, o: dict) -> dict:
    """The resolved options of ``modal`` that change its result (its identity and its JSON):
    the mode (points, grid, along), the tool mass, the points (default: the pick point), the
    load, the number of frequencies (only when not ``N_FREQ``); each checked here, before
    anything runs."""
    key = _modal_key(case, o)
    n = o.get("n_modes")
    if n is None:
        return key
    if not isinstance(n, bool) and isinstance(n, (int, np.integer)) and n == N_FREQ:
        return key
    from ..model.mechanism import build_mechanism

    n_e = int(build_mechanism(case.robot.to_core()).n_e)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= n_e:
        raise InputError("--frequencies", f"an integer from 1 to {n_e} (the model's elastic coordinates: "
                         f"robot.proximal.n_modes, robot.distal.n_modes, robot.distal.n_bending_modes), got {n!r}")
    key["n_modes"] = int(n)
    return key


def _modal_key(case: Case, o: dict) -> dict:
    if sum([o.get("points") is not None, o.get("grid") is not None, bool(o.get("along"))]) > 1:
        raise InputError("--point/--grid/--along", "give at most one of --point, --grid and --along")
    if o.get("load") is not None and (o.get("grid") is not None or o.get("along")):
        raise InputError("--load", "applies to --point only")
    m_tool = case.payload
    if o.get("payload") is not None:
        m_tool = float(_numbers(o["payload"], "a mass in kg", "--payload"))
        if not 0.0 <= m_tool <= MAX_PAYLOAD_KG:
            raise InputError("--payload", f"must be >= 0 kg and <= {MAX_PAYLOAD_KG:g} kg, got {m_tool:g}")
    if o.get("grid") is not None:
        g = o["grid"]
        if isinstance(g, bool) or not isinstance(g, (int, np.integer)) or not GRID_RANGE[0] <= g <= GRID_RANGE[1]:
            raise InputError("--grid", f"an integer from {GRID_RANGE[0]} to {GRID_RANGE[1]} points per axis, got {g!r}")
        return {"mode": "grid", "grid": int(g), "payload": m_tool}
    if o.get("along"):
        return {"mode": "along", "payload": m_tool}
    pts = o.get("points")
    arr = np.atleast_2d(_numbers(pts if pts is not None else [case.path.pick], "a list of [x, y] points [m]",
                                 "--point"))
    if arr.ndim != 2 or arr.shape[1] != 2 or not 1 <= arr.shape[0] <= MAX_POINTS:
        raise InputError("--point", f"1 to {MAX_POINTS} points [x, y] [m], got an array of shape {arr.shape}")
    key = {"mode": "points", "points": [list(map(float, p)) for p in arr], "payload": m_tool,
           "margin": case.ik.singularity_margin}
    if o.get("load") is not None:
        F = _numbers(o["load"], "a load [fx, fy] [N]", "--load")
        if F.shape != (2,) or np.max(np.abs(F)) > MAX_LOAD_N:
            raise InputError("--load", f"[fx, fy] with |f| <= {MAX_LOAD_N:g} N, got {F.tolist()}")
        key["load"] = [float(v) for v in F]
    return key


def modal_variant(key: dict) -> str:
    m = f"{key['payload']:g}kg" + (f"-{key['n_modes']}f" if "n_modes" in key else "")
    if key["mode"] == "grid":
        return f"grid{key['grid']}-{m}"
    if key["mode"] == "along":
        return f"along-{m}"
    return f"points-{digest(key, 8)}"


@register("modal", sections=("robot", "payload"), key=modal_key, option_upstream={"along": ("ik",)},
          variant=modal_variant)
def run_modal(case: Case, upstream: dict, *, points=None, payload=None, load=None,
              grid: int | None = None, along: bool = False, n_modes: int | None = None) -> StageResult:
    """``points`` (k, 2) [m], ``payload`` [kg] (default: the case payload), ``load`` (2,) [N],
    ``grid`` N for an N x N workspace map, ``along``: along the trajectory of the ``ik`` upstream;
    ``n_modes``: number of frequencies, lowest first (default ``N_FREQ``)."""
    robot = case.robot.to_core()
    n_modes = N_FREQ if n_modes is None else int(n_modes)     # checked by modal_key
    m_tool = case.payload if payload is None else float(payload)
    ds: dict[str, Quantity] = {}
    out: dict = {"mode": modal_key(case, dict(grid=grid, along=along))["mode"], "payload_kg": m_tool}
    summary = {"payload": Quantity(m_tool, "kg")}
    if grid is not None:
        reach = robot.proximal.length + robot.distal.length
        xs = np.linspace(-reach, reach, grid)
        ys = np.linspace(0.0, reach, grid)
        XX, YY = np.meshgrid(xs, ys)
        f = frequencies(robot, np.column_stack([XX.ravel(), YY.ravel()]), m_tool, n_modes,
                        unreachable="nan").reshape(grid, grid, n_modes)
        ds["grid/x"] = Quantity(xs, "m")
        ds["grid/y"] = Quantity(ys, "m")
        ds["grid/frequencies"] = Quantity(f, "Hz", "(ny, nx, k) lowest first; NaN out of reach or singular")
        ok = np.isfinite(f[..., 0])
        out.update({"grid": [grid, grid], "reachable_points": int(ok.sum()),
                    "frequency_range_hz": [[float(np.nanmin(f[..., i])), float(np.nanmax(f[..., i]))]
                                           for i in range(n_modes)],
                    "median_frequencies_hz": [float(np.nanmedian(f[..., i])) for i in range(n_modes)]})
    elif along:
        t = upstream["ik"]["joints/t"]
        q = upstream["ik"]["joints/q"]
        from ..kinematics import dgm  # the trajectory's points, from its joint angles

        X = dgm(robot, q[:, 0], q[:, 2])
        step = max(1, len(t) // 2000)  # frequencies vary slowly: <= ~2000 configurations
        t, X = t[::step], X[::step]
        f = frequencies(robot, X, m_tool, n_modes)
        ds["along/t"] = Quantity(t, "s")
        ds["along/position"] = Quantity(X, "m")
        ds["along/frequencies"] = Quantity(f, "Hz", "(n, k) lowest first")
        out["along_band_hz"] = _band(f)
        out["along_band_columns"] = ["min", "max", "mean", "half_range"]
    else:
        pts = np.atleast_2d(np.asarray(points if points is not None else [case.path.pick], dtype=float))
        check_points(robot, pts, case.ik.singularity_margin)
        f = frequencies(robot, pts, m_tool, n_modes)
        ds["points/position"] = Quantity(pts, "m")
        ds["points/frequencies"] = Quantity(f, "Hz", "(npts, k) lowest first")
        out["points"] = pts.tolist()
        out["frequencies_hz"] = f.tolist()
        if load is not None:
            F = np.asarray(load, dtype=float)
            dX, q_e = static_deflection(robot, pts, F, m_tool)
            ds["points/load"] = Quantity(F, "N")
            ds["points/deflection"] = Quantity(dX, "m", "static end-effector deflection, eqs. 2.105-2.108")
            ds["points/q_e"] = Quantity(q_e, "m", "static elastic coordinates")
            out["load_n"] = F.tolist()
            out["deflection_m"] = dX.tolist()
    return StageResult(datasets=ds, summary=summary, json=out)
