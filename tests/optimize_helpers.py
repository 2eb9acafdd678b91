"""Helpers of the optimize tests: designs drawn by a seeded random sampler (no simulation)."""

from __future__ import annotations

import optuna

from adeptsim.study.optimize_problem import Problem
from adeptsim.study.optimize_space import sample


def draw(case, n: int, seed: int) -> list:
    """``n`` draws of ``case``'s search space: ``(data, params, trial params)``, or None for a
    design the sampler prunes (every trial is told pruned: nothing is simulated)."""
    prob = Problem.of(case)
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=seed))
    out = []
    for _ in range(n):
        trial = study.ask()
        try:
            out.append(sample(trial, prob.dims, prob.base) + (trial.params,))
        except optuna.TrialPruned:
            out.append(None)
        study.tell(trial, state=optuna.trial.TrialState.PRUNED)
    return out
