"""The design problem of ``adeptsim optimize``: the metrics of a design, the constraints, the
start trial, and the Optuna objective of a trial (:class:`Problem`).

Decision variables are the case keys of ``optimize.space`` (:mod:`.optimize_space`); every
trial evaluates its design through the in-process API (:func:`adeptsim.study.evaluate.evaluate`:
the ``simulate`` stage, the full elastic model of chapter 4, and the ``ik`` and ``profile``
stages it reuses from the cache), so no subprocess is started per trial.  Metrics of a design:

``total_time``
    ``t_f + t_s``: the cycle time plus the settling time, after ``t_f``, of the end effector
    into ``simulation.settle_band`` about its static equilibrium at the place point, with the
    case's modal damping.  A trajectory that has not settled by the end of the settle window
    is charged the whole window (``t_f + simulation.hold_time``) and is infeasible under
    ``settled: true``.  Settling counts because a pick-and-place robot can only release the
    part once the tool stands still: a shorter ``t_f`` that rings for longer is not faster.
``max_torque``
    peak actuator torque of the elastic robot, the larger of the two motors [N m].
``residual_vibration``, ``rms_accel_error``
    the ``simulate`` metrics of the same names [m], [m/s^2].

Constraints (``optimize.constraints``) are given to Optuna as normalised violations
(``trial.set_constraint``; ``<= 0`` is feasible), which its samplers use to rank designs.  A design the case rejects (a blend that does
not fit, a clothoid pair beyond its ratio limit) or that leaves the workspace or cannot close
its loops is pruned with the reason in its user attributes: it never stops the study.

A study whose ``profile.law`` choices hold ``elastic_optimal`` (the optimal control problem on
the elastic model, solved inside each trial) starts from it: its first trial is the base
case's own path with ``profile.law: elastic_optimal`` (:func:`start_params`), so that the
study never returns a design slower than that law on the case's path
(:func:`adeptsim.study.optimize.enqueue_start`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..errors import AdeptError, InputError
from ..canonical import digest
from ..spec import Case
from ..spec.space import Dimension, check_space
from .optimize_space import get_key, sample

#: Violation recorded for every constraint of a pruned design (simulated ones are O(0.1-1)).
PRUNED_VIOLATION = 10.0

#: Per-trial metrics recorded in the study and in ``optimize.h5`` (name -> unit).
METRICS: dict[str, str] = {
    "total_time": "s", "cycle_time": "s", "settling_time": "s", "settled": "1",
    "max_torque": "N m", "max_torque_left": "N m", "max_torque_right": "N m",
    "residual_vibration": "m", "rms_accel_error": "m/s^2", "max_deflection": "m",
    "max_joint_rate": "rad/s", "min_transmission": "1",
}


def design_metrics(data: dict) -> dict[str, float]:
    """Metrics (:data:`METRICS`) of the design described by case ``data`` (a dict as the YAML
    holds, without an ``optimize`` section), from the full elastic simulation."""
    from .evaluate import evaluate

    case = Case.model_validate(data)
    sim = evaluate(data, stage="simulate")
    ik = evaluate(data, stage="ik")
    prof = evaluate(data, stage="profile")
    t_f = float(prof.get("cycle_time_s") or case.profile.cycle_time)
    t_s = sim.get("settling_time_s")
    settled = t_s is not None and math.isfinite(float(t_s))
    window = float(case.simulation.hold_time)
    tau = [float(v) for v in sim["max_torque_nm"]]
    return {
        "total_time": t_f + (float(t_s) if settled else window),
        "cycle_time": t_f,
        "settling_time": float(t_s) if settled else math.nan,
        "settled": 1.0 if settled else 0.0,
        "max_torque": max(tau), "max_torque_left": tau[0], "max_torque_right": tau[1],
        "residual_vibration": float(sim["residual_vibration_m"]),
        "rms_accel_error": float(sim["rms_accel_error_m_s2"]),
        "max_deflection": float(sim["max_deflection_m"]),
        "max_joint_rate": max(float(v) for v in ik["max_joint_rate_rad_s"]),
        "min_transmission": float(ik["min_transmission"]),
    }


def constraint_names(cons) -> list[str]:
    names = [k for k in ("max_torque_nm", "max_joint_rate_rad_s", "min_transmission")
             if getattr(cons, k) is not None]
    return names + (["settled"] if cons.settled else [])


def constraint_values(m: dict, cons) -> list[float]:
    """Normalised violations of ``optimize.constraints`` (Optuna's convention: <= 0 feasible)."""
    out = []
    if cons.max_torque_nm is not None:
        out.append((m["max_torque"] - cons.max_torque_nm) / cons.max_torque_nm)
    if cons.max_joint_rate_rad_s is not None:
        out.append((m["max_joint_rate"] - cons.max_joint_rate_rad_s) / cons.max_joint_rate_rad_s)
    if cons.min_transmission is not None:
        out.append((cons.min_transmission - m["min_transmission"]) / cons.min_transmission)
    if cons.settled:
        out.append(0.0 if m["settled"] else 1.0)
    return out


def base_data(case) -> dict:
    """The case's data without its ``optimize`` section: what every trial starts from."""
    data = case.model_dump(mode="json")
    data.pop("optimize", None)
    return data


def problem_identity(case) -> str:
    """Hash of the problem: the base case and the space, objectives and constraints (not the
    trial count, seed or sampler, which a resumed study may change)."""
    opt = case.optimize
    problem = {"case": base_data(case), "space": opt.space, "objectives": list(opt.objectives),
               "constraints": opt.constraints.model_dump(mode="json")}
    return digest(problem)


#: The law the first trial of a study starts from, when the space offers it.
START_LAW = "elastic_optimal"


def _law_choices(case) -> tuple | None:
    """The ``profile.law`` choices of the space, or None if the law is not searched."""
    dom = case.optimize.space.get("profile.law")
    return tuple(dom) if isinstance(dom, list) else None


def check_problem(case) -> None:
    """Refuse (:class:`InputError`, one line) a problem whose trials cannot be evaluated, before
    anything is written: a law of the space designed under the motor limits (``needs_motors``:
    ``time_optimal``, ``elastic_optimal``) in a base case without ``robot.motors`` (the schema
    refuses such a base law itself, but not a choice of the space)."""
    from ..profile import LAWS

    if case.robot.motors is not None:
        return
    need = [law for law in _law_choices(case) or () if getattr(LAWS.get(law), "needs_motors", False)]
    if need:
        raise InputError("optimize.space", f"profile.law {', '.join(need)} needs robot.motors "
                         "{max_torque: [l, r] N m, max_speed: [l, r] rad/s}, which this case does not "
                         "give; add robot.motors to the case or drop the law from the space")


class _StartTrial:
    """Stands in for an Optuna trial in :func:`sample`: answers every suggestion with the base
    case's value (``profile.law``: :data:`START_LAW`), a range's value clipped into the range
    the sampler offers, and records the answers under the names the sampler uses."""

    def __init__(self, base: dict):
        self.base = base
        self.params: dict[str, Any] = {}
        self.notes: list[str] = []

    def _want(self, name: str):
        key = name.split("|", 1)[0]  # "path.blend.e|clothoid": the clothoid's e
        return START_LAW if key == "profile.law" else get_key(self.base, key)

    def suggest_categorical(self, name, choices):
        value = self._want(name)
        if value is None and "none" in choices:  # an optional section the base case leaves out
            value = "none"
        if value not in choices:
            raise _NotInSpace(f"{name} = {value!r} of the base case is not among the choices {list(choices)}")
        self.params[name] = value
        return value

    def _range(self, name, low, high, cast):
        value = self._want(name)
        if value is None or isinstance(value, bool) or not isinstance(value, (int, float)):
            self.notes.append(f"{name} is not set in the base case: left to the sampler")
            return cast(low)
        clipped = cast(min(max(value, low), high))
        if clipped != value:
            self.notes.append(f"{name} = {value:g} of the base case is outside the searched "
                              f"{low:g}..{high:g}: clipped to {clipped:g}")
        self.params[name] = clipped
        return clipped

    def suggest_float(self, name, low, high, *, log=False, step=None):
        return self._range(name, float(low), float(high), float)

    def suggest_int(self, name, low, high, *, log=False, step=1):
        return self._range(name, int(low), int(high), int)


class _NotInSpace(Exception):
    pass


def start_params(case) -> tuple[dict | None, list[str]]:
    """The parameters of the start trial, as :func:`sample` suggests them (names included, e.g.
    ``path.blend.e|clothoid``): the base case's blend and other searched keys with
    ``profile.law: elastic_optimal``; and notes (a base value clipped into its range, or left to
    the sampler).  None (and why) if the space does not offer ``elastic_optimal`` or the base
    design is not in the space (a categorical's base value not among its choices)."""
    import optuna
    from pydantic import ValidationError


    choices = _law_choices(case)
    if not (START_LAW in choices if choices is not None else case.profile.law == START_LAW):
        return None, [f"profile.law: {START_LAW} is not searched"]
    base = base_data(case)
    trial = _StartTrial(base)
    try:
        data, _ = sample(trial, check_space(case.optimize.space, Case), base)
        Case.model_validate(data)
    except _NotInSpace as exc:
        return None, [f"the base design is not in the space ({exc})"]
    except (optuna.TrialPruned, ValidationError) as exc:
        return None, [f"the base design cannot be evaluated ({' '.join(str(exc).split())[:200]})"]
    return trial.params, trial.notes


@dataclass
class Problem:
    """What a trial needs: the base data, the dimensions, objectives and constraints."""

    base: dict
    dims: list[Dimension]
    objectives: list[str]
    constraints: Any

    @classmethod
    def of(cls, case) -> "Problem":
        opt = case.optimize
        return cls(base_data(case), check_space(opt.space, Case), list(opt.objectives), opt.constraints)

    def objective(self, trial):
        """Optuna objective: sample, validate, simulate; prune what cannot be evaluated."""
        data = self.suggest(trial)
        try:
            m = design_metrics(data)
        except AdeptError as exc:
            self.prune(trial, str(exc))
        return self.record(trial, m)

    def suggest(self, trial) -> dict:
        """The case data of ``trial``'s design (sampled, validated); a design that cannot be
        evaluated is pruned here (:class:`optuna.TrialPruned`, the reason in its attributes)."""
        import optuna
        from pydantic import ValidationError


        try:
            data, params = sample(trial, self.dims, self.base)
        except optuna.TrialPruned as exc:
            self.prune(trial, str(exc))
        trial.set_user_attr("params", params)
        try:
            Case.model_validate(data)
        except ValidationError as exc:
            err = exc.errors()[0]
            loc = ".".join(str(p) for p in err["loc"] if not str(p).startswith(("function-", "literal")))
            self.prune(trial, f"{loc}: {err['msg'].removeprefix('Value error, ')}")
        return data

    def record(self, trial, m: dict) -> tuple:
        """Store the metrics ``m`` and the constraint violations on ``trial``; its objective values."""
        names = constraint_names(self.constraints)
        cons = constraint_values(m, self.constraints)
        trial.set_user_attr("metrics", m)
        trial.set_user_attr("constraints", cons)
        for name, value in zip(names, cons):
            trial.set_constraint(name, value)
        return tuple(m[o] for o in self.objectives)

    def prune(self, trial, reason: str):
        """Prune ``trial`` (raises :class:`optuna.TrialPruned`)."""
        self._prune(trial, constraint_names(self.constraints), reason)

    @staticmethod
    def _prune(trial, names: list[str], reason: str):
        """Prune a design that cannot be evaluated; it counts as far infeasible for the sampler."""
        import optuna

        trial.set_user_attr("reason", reason)
        for name in names:
            trial.set_constraint(name, PRUNED_VIOLATION)
        raise optuna.TrialPruned(reason)
