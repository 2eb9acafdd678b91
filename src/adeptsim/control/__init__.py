"""Closed-loop joint control of the elastic robot (numerical core, no I/O).

* :mod:`~adeptsim.control.controllers`: ``pd``, ``pid``, ``computed_torque`` and their registry;
* :mod:`~adeptsim.control.gains`: gains from a bandwidth and damping ratio of the rigid joint loop;
* :mod:`~adeptsim.control.loop`: the sampled loop (servo rate, zero-order hold, delay, encoder,
  torque limits);
* :mod:`~adeptsim.control.feedforward`: none, rigid or elastic inverse-model torques;
* :mod:`~adeptsim.control.track`: the closed-loop run of a cycle with the direct model (eq. 2.46);
* :mod:`~adeptsim.control.linear`: the linearised loop at a pose with python-control (margins,
  poles, step response).
"""

from adeptsim.control.controllers import CONTROLLERS, PD, PID, ComputedTorque, Controller, make_controller
from adeptsim.control.feedforward import FEEDFORWARD, feedforward_torques
from adeptsim.control.loop import ServoLoop, servo_nodes
from adeptsim.control.track import TrackResult, track

__all__ = ["CONTROLLERS", "PD", "PID", "ComputedTorque", "Controller", "make_controller", "FEEDFORWARD",
           "feedforward_torques", "ServoLoop", "servo_nodes", "TrackResult", "track"]
