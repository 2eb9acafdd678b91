"""What an ``optimize`` study found: the trial table, the feasible set, the Pareto front, the
best design as a complete case, and the thesis's twelve trajectories of the same case to
compare with (3 blends x 4 motion laws at the case's t_f, section 4.2)."""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from typing import Any

from ..errors import AdeptError
from .optimize import START_ATTR
from .optimize_problem import METRICS, base_data, constraint_names, design_metrics
from .optimize_space import apply_params

#: The thesis's twelve trajectories of a case: (path, law, accel_fraction), d = e = 25 mm.
THESIS_PATHS = ("lame", "clothoid", "polar")
THESIS_LAWS = (("poly7", None), ("bangbang", None), ("trapezoid", 0.25), ("trapezoid", 0.125))


@dataclass
class TrialRow:
    number: int
    state: str                      # COMPLETE, PRUNED, FAIL (interrupted)
    params: dict[str, Any]
    metrics: dict[str, float]
    constraints: list[float]
    values: list[float] | None
    reason: str = ""
    #: the start trial (elastic_optimal on the base case's path, :func:`~.optimize.start_params`)
    start: bool = False

    @property
    def feasible(self) -> bool:
        return self.state == "COMPLETE" and all(c <= 0 for c in self.constraints)


@dataclass
class Results:
    objectives: list[str]
    constraint_names: list[str]
    rows: list[TrialRow]
    pareto: list[TrialRow] = field(default_factory=list)
    best: TrialRow | None = None

    @property
    def start(self) -> TrialRow | None:
        """The start trial that finished (the last one if it was enqueued again), else None."""
        done = [r for r in self.rows if r.start and r.state in ("COMPLETE", "PRUNED")]
        return done[-1] if done else None

    @property
    def n_feasible(self) -> int:
        return sum(r.feasible for r in self.rows)


def _dominates(a: list[float], b: list[float]) -> bool:
    return all(x <= y for x, y in zip(a, b)) and any(x < y for x, y in zip(a, b))


def front(points: list[list[float]]) -> list[int]:
    """Indices of the non-dominated points (minimisation), in the order given."""
    return [i for i, p in enumerate(points) if not any(_dominates(q, p) for j, q in enumerate(points) if j != i)]


def pareto_axes(objectives: list[str]) -> list[str]:
    """The objectives the front is taken over; with one objective, that and the peak torque."""
    if len(objectives) > 1:
        return list(objectives)
    return list(objectives) + (["max_torque"] if objectives[0] != "max_torque" else ["total_time"])


def collect(study, case) -> Results:
    """The trial table of ``study`` (its ended trials: COMPLETE, PRUNED, FAIL; a trial another
    run is still running, or one enqueued and not started, is not a result) and its feasible
    Pareto front and best trial."""
    from optuna.trial import TrialState

    opt = case.optimize
    rows = []
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL)):
        rows.append(TrialRow(
            number=t.number, state=t.state.name, params=dict(t.user_attrs.get("params", {})),
            metrics=dict(t.user_attrs.get("metrics", {})), constraints=list(t.user_attrs.get("constraints", [])),
            values=list(t.values) if t.values is not None else None, reason=str(t.user_attrs.get("reason", "")),
            start=START_ATTR in t.user_attrs))
    res = Results(list(opt.objectives), constraint_names(opt.constraints), rows)
    feas = [r for r in rows if r.feasible]
    axes = pareto_axes(res.objectives)
    pts = [[r.metrics[a] for a in axes] for r in feas]
    idx = front(pts)
    res.pareto = sorted((feas[i] for i in idx), key=lambda r: [r.metrics[a] for a in axes])
    if feas:
        res.best = min(feas, key=lambda r: ([r.metrics[o] for o in res.objectives], r.number))
    return res


def design_data(case, params: dict) -> dict:
    """The complete case data of a design: the base case with the trial's keys set."""
    return apply_params(base_data(case), params)


def best_case_yaml(case, row: TrialRow) -> str:
    """``best.yaml``: a complete case (no ``optimize`` section) that reproduces ``row`` with
    ``adeptsim simulate best.yaml``; floats are written exactly (shortest repr)."""
    import yaml

    from ..spec import Case

    data = design_data(case, row.params)
    data["name"] = f"{case.name}-best"
    c = Case.model_validate(data)
    text = yaml.safe_dump({k: v for k, v in c.model_dump(mode="json").items() if k != "optimize"},
                          sort_keys=False)
    objs = ", ".join(f"{o} = {row.metrics[o]:.6g} {METRICS[o]}" for o in case.optimize.objectives)
    return (f"# written by adeptsim optimize: trial {row.number} of study '{case.name}' ({objs})\n"
            f"# reproduce: adeptsim simulate THIS_FILE --json\n" + text)


def thesis_designs(case) -> list[tuple[str, dict]]:
    """The thesis's twelve trajectories of ``case`` (label, case data) at its t_f."""
    base = base_data(case)
    out = []
    for path in THESIS_PATHS:
        for law, tau in THESIS_LAWS:
            data = copy.deepcopy(base)
            blend = dict(data["path"]["blend"], type=path, d=0.025, e=0.025)
            data["path"]["blend"] = blend
            prof = {k: v for k, v in data["profile"].items() if k in ("cycle_time",)}
            prof["law"] = law
            if tau is not None:
                prof["accel_fraction"] = tau
            data["profile"] = prof
            label = f"{path} {law}" + (f" 1/{round(1 / tau)}" if tau else "")
            out.append((label, data))
    return out


def evaluate_references(case, progress=None) -> list[dict]:
    """Metrics of the twelve thesis trajectories (NaN where a design cannot be simulated)."""
    refs = []
    designs = thesis_designs(case)
    for i, (label, data) in enumerate(designs):
        try:
            m = design_metrics(data)
            reason = ""
        except AdeptError as exc:
            m, reason = {k: math.nan for k in METRICS}, str(exc)
        refs.append({"label": label, **m, "reason": reason})
        if progress:
            progress(i + 1, len(designs))
    return refs


def dominated_by_front(res: Results, refs: list[dict], axes=("total_time", "max_torque")) -> list[bool]:
    """For each reference: is there a Pareto point no worse on both axes and better on one?"""
    pts = [[r.metrics[a] for a in axes] for r in res.pareto]
    out = []
    for ref in refs:
        q = [ref[a] for a in axes]
        out.append(all(math.isfinite(v) for v in q) and any(_dominates(p, q) for p in pts))
    return out


def row_json(row: TrialRow, objectives: list[str]) -> dict:
    from ..canonical import jsonable

    return jsonable({"trial": row.number, "params": row.params,
                     "objectives": {o: row.metrics.get(o) for o in objectives},
                     "metrics": row.metrics})
