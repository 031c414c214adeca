"""Planning: holonomic path (OMPL) -> subdivision -> shortcuts -> certification.

One concept per module: ``_ompl`` (the only module importing OMPL), ``holonomic``,
``subdivide``, ``optimize``, ``certify``, ``chain`` (a path of local paths),
``direct`` (planning in OMPL's Reeds-Shepp/Dubins spaces), ``pipeline`` (:func:`plan`).
"""

from nhplan.planning.pipeline import PLANNABLE, plan, steering_for
from nhplan.planning._ompl import PLANNERS

__all__ = ["plan", "steering_for", "PLANNABLE", "PLANNERS"]
