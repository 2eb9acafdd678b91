"""Helpers shared by the stages: build core objects from the validated case.

This is where case keys meet the core's parameters: :func:`law_context` gathers what a law may
need (path, robot, payload, gravity, motor limits, the modal model), :func:`build_law` builds
the law of ``profile.law`` and, with ``profile.shaper``, shapes it
(:func:`adeptsim.profile.shape_law`).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..path import build_cycle
from ..profile import LAWS, LawContext, Motors, get_shaper, shape_law
from ..spec import Case, PathSpec


def build_path(spec: PathSpec):
    """The exact arc-length evaluator of the Adept cycle described by ``spec``."""
    b = spec.blend
    return build_cycle(pick=tuple(spec.pick), lift=spec.lift, traverse=spec.traverse,
                       blend=b.type, d=b.d, e=b.e, degree=b.degree)


def law_context(case: Case, path=None, robot=None) -> LawContext:
    """The :class:`~adeptsim.profile.LawContext` of ``case`` (``robot`` overrides the case's
    robot, e.g. the nominal one a shaper is designed on)."""
    from ..model.mechanism import build_mechanism
    from ..model.modal import frequencies

    path = build_path(case.path) if path is None else path
    robot = case.robot.to_core() if robot is None else robot
    m = case.robot.motors
    motors = None if m is None else Motors(tuple(m.max_torque), tuple(m.max_speed),
                                           None if m.max_accel is None else tuple(m.max_accel))
    payload = float(case.payload)

    def freqs(X):
        return frequencies(robot, np.atleast_2d(X), payload)

    return LawContext(path=path, cycle_time=float(case.profile.cycle_time), robot=robot, payload=payload,
                      gravity=tuple(case.gravity), motors=motors, frequencies=freqs,
                      n_modes=int(build_mechanism(robot).n_e))


def build_law(case: Case, path=None, *, context: LawContext | None = None, shaped: bool = True):
    """The motion law of ``case.profile`` (shaped when ``profile.shaper`` is set and ``shaped``)."""
    prof = case.profile
    if prof.shaper is None and prof.law in ("poly7", "trapezoid", "bangbang"):
        return LAWS[prof.law].build(prof.law_params, None)  # the analytic laws need no context
    ctx = law_context(case, path) if context is None else context
    base = LAWS[prof.law].build(prof.law_params, ctx)
    sh = prof.shaper
    if sh is None or not shaped:
        return base
    bad = [m for m in sh.modes if m > ctx.n_modes]
    if bad:
        raise InputError("profile.shaper.modes", f"modes = {list(sh.modes)}: the elastic model of this robot has "
                         f"{ctx.n_modes} modes (1..{ctx.n_modes}); mode {bad[0]} does not exist")
    shapers = [get_shaper(sh.type, sh.damping) for _ in sh.modes]
    cols = [m - 1 for m in sh.modes]
    if sh.frequency == "auto":
        def f_modes(X):
            return ctx.frequencies(X)[:, cols]
    else:
        f_modes = list(sh.frequency)
    own = base.duration is not None  # jerk_limited, time_optimal: the shaper adds to their duration
    return shape_law(base, shapers, duration=base.duration if own else prof.cycle_time,
                     fit="base" if own else "total", frequencies=f_modes, position_of_s=ctx.position_of_s,
                     space=sh.space, names=[sh.type] * len(sh.modes))


def cycle_time_of(case: Case, law) -> float:
    """The total duration [s] of ``law`` for ``case``: its own, or ``profile.cycle_time``."""
    return float(law.duration) if getattr(law, "duration", None) is not None else float(case.profile.cycle_time)
