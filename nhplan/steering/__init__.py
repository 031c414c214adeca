"""Steering methods behind one interface (``distance``, ``interpolate``, ``path``).

- :class:`ReedsShepp` — forwards and backwards, locally controllable;
- :class:`Dubins` — forwards only, *not* locally controllable.

:func:`check_steering` is the self-test every method must pass.
"""

from nhplan.steering.base import LocalPath, Steering
from nhplan.steering.reeds_shepp import ReedsShepp
from nhplan.steering.dubins import Dubins
from nhplan.steering.check import check_steering

METHODS = {"reeds-shepp": ReedsShepp, "dubins": Dubins}


def make_steering(name: str, radius: float) -> Steering:
    try:
        return METHODS[name](radius)
    except KeyError:
        from nhplan.errors import NhplanError
        raise NhplanError(f"unknown steering method {name!r}; methods: {', '.join(METHODS)}",
                          entry="model") from None


__all__ = ["LocalPath", "Steering", "ReedsShepp", "Dubins", "check_steering", "make_steering", "METHODS"]
