"""Where the linearised elastodynamic model holds.

The linearised inverse dynamic model (eqs. 2.49-2.50) expands the equations of motion about
the rigid motion to first order in the elastic coordinates ``q_e``; its error grows with the
deflection relative to the link lengths.  Measured on the thesis robot (set 1, poly7, against
``simulate --nonlinear``, which keeps every term): the peak torques differ by 0.1 % at a
largest deflection of 47 um (t_f = 0.3 s), 1 % at 0.77 mm (0.1 s), 3 % at 4.2 mm (0.05 s),
10 % at 10.6 mm (0.03 s) and 70-110 % at 16 mm (0.02 s); at 7.6 mm (100 kg payload) the
nonlinear loop closure no longer converges.  :data:`LINEAR_DEFLECTION_LIMIT` is the deflection,
as a fraction of the shortest link, above which the linearised torques are no longer within
about 1 % of the nonlinear model's (0.6 mm on the thesis robot).
"""

from __future__ import annotations

from adeptsim.robot import Robot

__all__ = ["LINEAR_DEFLECTION_LIMIT", "deflection_ratio", "linearisation_warning"]

#: Largest elastic deflection, as a fraction of the shortest link length, where the linearised
#: model's torques stay within about 1 % of the nonlinear model's (module docstring).
LINEAR_DEFLECTION_LIMIT = 2.5e-3


def deflection_ratio(robot: Robot, max_deflection: float) -> float:
    """The largest elastic deflection ``max |q_e|`` [m] as a fraction of the shortest link length."""
    return float(max_deflection) / min(robot.proximal.length, robot.distal.length)


def linearisation_warning(robot: Robot, max_deflection: float) -> str | None:
    """A one-line warning when the deflection is beyond :data:`LINEAR_DEFLECTION_LIMIT`, else None."""
    ratio = deflection_ratio(robot, max_deflection)
    if ratio <= LINEAR_DEFLECTION_LIMIT:
        return None
    return (f"the linearised model is outside its validity: the largest elastic deflection is "
            f"{1e3 * max_deflection:.3g} mm, {100 * ratio:.2g} % of the shortest link (above "
            f"{100 * LINEAR_DEFLECTION_LIMIT:g} % its torques differ from the nonlinear model's by more than "
            f"about 1 %): rerun with --nonlinear, or lengthen the cycle or lighten the payload")


def static_sag(robot: Robot, q_a, q_p, *, payload: float, gravity, nonlinear: bool = False) -> float | None:
    """The largest elastic deflection ``max |q_e|`` [m] of the robot at rest under gravity with
    the actuators held at ``q_a`` ``(2,)`` (rigid passive coordinates ``q_p`` ``(8,)``), the
    static equilibrium of :func:`~adeptsim.dynamics.idm.static_equilibrium`; ``None`` when the
    deformed mechanism cannot close its loops there (it cannot hold its own weight)."""
    import numpy as np

    from adeptsim.dynamics import end_effector, idm
    from adeptsim.errors import ClosureError
    from adeptsim.model import mechanism as mm

    mech = mm.build_mechanism(robot)
    qa = np.asarray(q_a, dtype=float).reshape(1, -1)
    qe, qp = idm.static_equilibrium(mech, qa, np.asarray(q_p, dtype=float).reshape(1, -1), payload=payload,
                                    gravity=gravity, nonlinear=nonlinear)
    rest_a, rest_e = np.zeros_like(qa), np.zeros_like(qe)
    try:
        end_effector.end_effector_motion(mech, qa, qe, qp, rest_a, rest_e, rest_a, rest_e)
    except ClosureError:
        return None
    return float(np.max(np.abs(qe)))
