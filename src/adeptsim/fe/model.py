"""The five-bar as an Exudyn finite-element model, independent of the AMM.

Each link is a chain of ``n_elements`` 2-D ANCF cable elements (``ObjectANCFCable2D``:
Euler-Bernoulli, geometrically exact, cubic Hermite position field with nodes
``(x, y, x', y')`` of type ``NodePoint2DSlope1``), axial and bending stiffness ``EA`` and
``EI`` and mass ``rho A`` per length of the link (the AMM's assumptions: no shear, no rotary
inertia, but every link flexible in both axial and bending deformation).

Joints, all as ``CoordinateConstraint`` on nodal coordinates (which Exudyn stores as
displacements from the reference configuration, so the links are built in the rigid pose
of the end-effector point ``X0`` with coincident pins):

* motor ``i``: the base node of proximal link ``i`` held at ``(-+a, 0)`` and its slope vector
  prescribed to ``(cos q_a,i(t), sin q_a,i(t))`` (a clamp turned by the motor); the motor
  torque is the virtual work of the two slope-constraint forces for a rotation of the slope,
  ``tau_i = -sin(q) lambda_x' + cos(q) lambda_y'`` (up to the sign convention of the
  multipliers, fixed in :func:`motor_torques` against the static torque of gravity);
* elbows and end effector: the position coordinates of the two link ends equal (pins: the
  slopes are free); the payload is a point mass (``ObjectMassPoint2D``) pinned to both
  distal tips;
* gravity: ``LoadMassProportional`` on every element and a force on the payload.

The slope prescription also fixes the axial strain at the base node (``|r'| = 1``), which
makes the first element of each proximal link axially stiffer: measured on a lone clamped
link, the axial compliance is 5.9 %, 2.9 % and 1.5 % low with 2, 4 and 8 elements (about
``0.12 / n_elements``).  The AMM's proximal links are axially rigid altogether, and the
replay's peak torques move by < 0.15 % and its residual vibration by 0.6 % from 2 to 8
elements (docs/fe_check.md), so this does not show in the comparison.

The AMM's proximal links are axially rigid (eq. 2.4: bending modes only), the FE model's are
not.  ``proximal_axial_factor`` (a diagnostic, default 1: the physical link) multiplies their
``EA`` so that the FE model can also be run on the AMM's problem in that respect: with a factor
of 100 the set-2 / 1/8-trapezoid replay is within 0.01 % of the rigid limit (factor 10 gives
90 % of the change, as ``1 - 1/factor``); ``bench/bench_fecheck.py --diagnose`` uses it to
split the AMM-FE difference (``docs/convergence.md``).

Exudyn is imported inside the functions (optional extra ``adeptsim[fe]``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from adeptsim.model import mechanism as mm
from adeptsim.robot import Robot

__all__ = ["FiveBarFE", "build_fe", "LINKS"]

#: Link order of :attr:`FiveBarFE.link_nodes`.
LINKS = ("11", "12", "21", "22")


@dataclass
class FiveBarFE:
    """An assembled Exudyn system of the five-bar and the handles to read it.

    Attributes
    ----------
    SC, mbs:
        Exudyn ``SystemContainer`` and ``MainSystem`` (assembled).
    link_nodes:
        ``{link: [node numbers along the link]}``.
    link_dirs:
        ``{link: (2,) unit vector of the undeformed link}``.
    payload_node:
        Node of the payload point mass, or ``None`` with no payload.
    motor_constraints:
        ``[(cx', cy') for motor 0 and 1]``: object numbers of the slope constraints.
    q_a0:
        ``(2,)`` actuated angles of the reference pose [rad].
    drive:
        Mutable holder of the motor law: ``drive["q_a"](t) -> (2,)`` [rad]; the offset user
        functions read it, so a replay only swaps the function.
    """

    SC: object
    mbs: object
    link_nodes: dict
    link_dirs: dict
    payload_node: int | None
    motor_constraints: list
    q_a0: np.ndarray
    X0: np.ndarray
    n_elements: int
    drive: dict = field(default_factory=dict)

    def end_effector_node(self) -> int:
        """Node whose position is the end effector (payload node or the left distal tip)."""
        return self.payload_node if self.payload_node is not None else self.link_nodes["12"][-1]


def build_fe(robot: Robot, X0, *, n_elements: int = 8, payload: float = 0.0, gravity=(0.0, 0.0),
             proximal_axial_factor: float = 1.0) -> FiveBarFE:
    """Build the FE five-bar in the rigid pose of end-effector point ``X0`` (2,) [m].

    ``n_elements`` ANCF elements per link; ``payload`` [kg] point mass at the end effector;
    ``gravity`` (2,) [m/s^2] (zero for the modal analysis, as the AMM's);
    ``proximal_axial_factor``: multiplier of the proximal links' ``EA`` (diagnostic, module
    docstring; 1 = the physical links).  The motors hold ``q_a0`` until
    :attr:`FiveBarFE.drive` is given a law.
    """
    if not (np.isfinite(proximal_axial_factor) and proximal_axial_factor >= 1.0):
        raise ValueError(f"proximal_axial_factor must be a finite number >= 1, got {proximal_axial_factor!r}")
    import exudyn as exu
    from exudyn import itemInterface as ii

    X0 = np.asarray(X0, dtype=float).reshape(2)
    qa, qp = mm.rigid_configuration(robot, X0[None, :])
    qa, qp = qa[0], qp[0]
    a = robot.base_offset
    pts = {
        "11": (np.array([-a, 0.0]), qp[0:2]),
        "12": (qp[0:2], qp[6:8]),
        "21": (np.array([a, 0.0]), qp[3:5]),
        "22": (qp[3:5], qp[6:8]),
    }
    E, rho = robot.youngs_modulus, robot.density
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g3 = [float(gravity[0]), float(gravity[1]), 0.0]
    ground = mbs.AddNode(ii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    mg = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    link_nodes, link_dirs = {}, {}
    for name in LINKS:
        link = robot.proximal if name[1] == "1" else robot.distal
        p0, p1 = pts[name]
        d = (p1 - p0) / np.linalg.norm(p1 - p0)
        L = float(np.linalg.norm(p1 - p0))
        nodes = []
        for k in range(n_elements + 1):
            p = p0 + (p1 - p0) * k / n_elements
            nodes.append(mbs.AddNode(ii.NodePoint2DSlope1(referenceCoordinates=[p[0], p[1], d[0], d[1]])))
        for k in range(n_elements):
            elem = mbs.AddObject(ii.ObjectANCFCable2D(
                nodeNumbers=[nodes[k], nodes[k + 1]], length=L / n_elements,
                massPerLength=rho * link.area, bendingStiffness=E * link.second_moment,
                axialStiffness=E * link.area * (proximal_axial_factor if name[1] == "1" else 1.0),
                useReducedOrderIntegration=0,
            ))
            if any(g3):
                mb = mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=elem))
                mbs.AddLoad(ii.LoadMassProportional(markerNumber=mb, loadVector=g3))
        link_nodes[name], link_dirs[name] = nodes, d

    def coord(node, c):
        return mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=node, coordinate=c))

    def tie(n0, n1):  # pin: equal displacements of the positions of two nodes
        for c in (0, 1):
            mbs.AddObject(ii.CoordinateConstraint(markerNumbers=[coord(n0, c), coord(n1, c)]))

    drive = {"q_a": lambda t: qa}
    motors = []
    for leg, name in enumerate(("11", "21")):
        n0 = link_nodes[name][0]
        for c in (0, 1):
            mbs.AddObject(ii.CoordinateConstraint(markerNumbers=[mg, coord(n0, c)]))
        # slope (x', y') = (cos q, sin q): displacement from the reference (cos q0, sin q0)
        q0 = float(qa[leg])
        ref = (np.cos(q0), np.sin(q0))
        fns = (np.cos, np.sin)
        pair = []
        for c in (0, 1):
            def offset(mbs_, t, item, l_off, c=c, leg=leg, ref=ref):
                return float(fns[c](drive["q_a"](t)[leg]) - ref[c])
            pair.append(mbs.AddObject(ii.CoordinateConstraint(
                markerNumbers=[mg, coord(n0, 2 + c)], offsetUserFunction=offset)))
        motors.append(tuple(pair))
    tie(link_nodes["11"][-1], link_nodes["12"][0])
    tie(link_nodes["21"][-1], link_nodes["22"][0])
    payload_node = None
    if payload > 0:
        payload_node = mbs.AddNode(ii.NodePoint2D(referenceCoordinates=[X0[0], X0[1]]))
        body = mbs.AddObject(ii.ObjectMassPoint2D(mass=float(payload), nodeNumber=payload_node))
        if any(g3):
            mb = mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=body))
            mbs.AddLoad(ii.LoadMassProportional(markerNumber=mb, loadVector=g3))
        tie(link_nodes["12"][-1], payload_node)
        tie(link_nodes["22"][-1], payload_node)
    else:
        tie(link_nodes["12"][-1], link_nodes["22"][-1])
    mbs.Assemble()
    return FiveBarFE(SC, mbs, link_nodes, link_dirs, payload_node, motors, qa, X0, int(n_elements), drive)
