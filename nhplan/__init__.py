"""nhplan: motion planning for nonholonomic vehicles.

A holonomic planner finds an obstacle-avoiding path that ignores the rolling
constraints; a locally controllable steering method makes it feasible by
recursive subdivision (Murray 1990, ch. 5; Laumond et al. 1994).

>>> import nhplan
>>> spec = nhplan.load_map("maps/parking.yaml")          # doctest: +SKIP
>>> spec.world.bounds                                      # doctest: +SKIP
(0.0, 0.0, 30.0, 20.0)
"""

__version__ = "0.1.0"

from nhplan.errors import NhplanError, MapError, VehicleError, QueryError  # noqa: E402
from nhplan.world import World, load_map, MapSpec, Query  # noqa: E402
from nhplan.vehicles import Vehicle, load_vehicle, preset_names  # noqa: E402

__all__ = [
    "NhplanError", "MapError", "VehicleError", "QueryError",
    "World", "load_map", "MapSpec", "Query",
    "Vehicle", "load_vehicle", "preset_names",
]
