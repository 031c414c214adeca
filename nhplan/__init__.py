"""nhplan: motion planning for nonholonomic vehicles.

A holonomic planner finds an obstacle-avoiding path that ignores the rolling
constraints; a locally controllable steering method makes it feasible by
recursive subdivision (Murray 1990, ch. 5; Laumond et al. 1994). The design is
in ``docs/design.md``.

The public API is here: :func:`load_map`, :func:`plan` and its :class:`PlanResult`,
the steering methods :class:`ReedsShepp` and :class:`Dubins`, :func:`analyze` and
:func:`get_system`. The planner, the steerings and the analysis are imported on
first use, so that ``import nhplan`` stays light.

>>> import nhplan
>>> spec = nhplan.load_map("maps/parking.yaml")
>>> spec.world.bounds
(0.0, 0.0, 32.0, 12.0)
>>> q = spec.query("park")
>>> r = nhplan.plan(spec.world, spec.default_vehicle(), q.start, q.goal, time_limit=5, restarts=0)
>>> r.status, r.metrics["length"] > 0
(<PlanStatus.SOLVED: 'solved'>, True)
>>> round(nhplan.ReedsShepp(4.0).distance([0, 0, 0], [0, 2, 0]), 4)
7.6655
>>> nhplan.analyze(nhplan.get_system("car-steer")).growth_vector
[2, 3, 4]
"""

__version__ = "0.1.0"

from nhplan.errors import NhplanError, MapError, VehicleError, QueryError  # noqa: E402
from nhplan.world import World, load_map, MapSpec, Query  # noqa: E402
from nhplan.vehicles import Vehicle, load_vehicle, preset_names  # noqa: E402

#: names imported on first use -> their module
_LAZY = {"plan": "nhplan.planning", "PlanResult": "nhplan.result", "PlanStatus": "nhplan.result",
         "ReedsShepp": "nhplan.steering", "Dubins": "nhplan.steering", "make_steering": "nhplan.steering",
         "analyze": "nhplan.analysis", "get_system": "nhplan.analysis"}


def __getattr__(name):
    if name in _LAZY:
        import importlib
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'nhplan' has no attribute {name!r}")


__all__ = [
    "NhplanError", "MapError", "VehicleError", "QueryError",
    "World", "load_map", "MapSpec", "Query",
    "Vehicle", "load_vehicle", "preset_names", *_LAZY,
]
