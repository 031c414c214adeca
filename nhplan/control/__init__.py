"""Closed-loop execution of planned paths and time-varying point stabilisation (thesis ch. 7).

- :mod:`~nhplan.control.plant`: the true kinematics with a steering servo and disturbances;
- :mod:`~nhplan.control.reference`: a plan cut at its cusps into segments;
- :mod:`~nhplan.control.controllers`: open loop, time-varying LQR, pure pursuit, Stanley;
- :mod:`~nhplan.control.simulate`: :func:`track` and :func:`monte_carlo`;
- :mod:`~nhplan.control.stabilize`: time-varying feedback that stabilises a point, where
  Brockett's condition says no continuous static feedback can.
"""

from nhplan.control.controllers import CONTROLLERS, make_controller
from nhplan.control.reference import Reference, Segment, plan_for_tracking, tracking_vehicle
from nhplan.control.simulate import TOLERANCE, Disturbances, MonteCarlo, TrackResult, monte_carlo, track

__all__ = ["CONTROLLERS", "Disturbances", "MonteCarlo", "Reference", "Segment", "TOLERANCE", "TrackResult",
           "make_controller", "monte_carlo", "plan_for_tracking", "track", "tracking_vehicle"]
