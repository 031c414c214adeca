"""The planner's steering for ``car-steer`` and ``trailers`` vehicles: sinusoids through the
vehicle's chained form, in the layout of the planner's configurations
(:attr:`~nhplan.vehicles.Vehicle.configuration_names`).

:class:`ChainedSteering` offers the local paths from ``a`` to ``b`` most direct first
(:meth:`~ChainedSteering.candidates`): polynomial inputs (``v1`` constant, so no cusp inside the
piece), then the one-step sinusoids of thesis §6.2 at a few frequencies, whose amplitude shrinks
with the distance (locally controllable: subdivision ends), and turning the wheels in place
where only the steering angle changes (:class:`InPlacePiece`, in closed form).
:class:`ChainedPiece` is one of the sinusoids; both have the local path interface of
:class:`~nhplan.steering.base.LocalPath` (``length``, ``cusps``, ``lengths``,
``first_gear``/``last_gear``, ``sample``, ``segments``, ``word``, ``empty``).
"""

from __future__ import annotations

import math

import numpy as np

from nhplan.errors import NhplanError
from nhplan.steering.base import Gears

#: the most samples one piece is cut into
MAX_PIECE_SAMPLES = 20000


class ChainedPiece(Gears):
    """One steered local path: a :class:`~nhplan.steering.chained.SinusoidPath` of the vehicle's
    chained form. ``sample(step)`` -> states ``(K, m)``, gear ``(K,)``, arc length ``(K,)``.

    ``variant``: ``"polynomial"`` (no cusp inside) or ``"onestep"``."""

    def __init__(self, vehicle, chain, path, variant: str):
        self.vehicle, self.chain, self.path, self.variant = vehicle, chain, path, variant
        self.q0 = np.asarray(path.q0, dtype=float)
        self.q1 = np.asarray(path.q1, dtype=float)
        self.duration = path.duration
        self._cache = {}

    def states_at(self, t) -> np.ndarray:
        z = self.path.chained.z_at(t)
        return self.path._to_world(self.chain.from_chained(z))

    def speed_at(self, t) -> np.ndarray:
        """The car's speed (the sign is the gear) at times ``t``."""
        z = self.path.chained.z_at(t)
        ql = self.chain.from_chained(z)
        return self.chain.inputs(ql, z, self.path.chained.inputs_at(t))[:, 0]

    def extent(self) -> float:
        """The total footprint motion (m), from a coarse sampling."""
        if "extent" not in self._cache:
            P = self.states_at(np.linspace(0.0, self.duration, 65))
            self._cache["extent"] = float(self.vehicle.motion_bound(P).sum())
        return self._cache["extent"]

    def sample(self, step: float = 0.05):
        if step not in self._cache:
            K = int(min(MAX_PIECE_SAMPLES, math.ceil(1.5 * self.extent() / step))) + 2
            t = np.linspace(0.0, self.duration, K)
            P = self.states_at(t)
            P[0], P[-1] = self.q0, self.q1
            u = self.speed_at(0.5 * (t[1:] + t[:-1]))
            g = np.where(u >= 0, 1, -1)
            gear = np.r_[g, g[-1]]
            s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(P[:, :2], axis=0).T))]
            self._cache[step] = (P, gear, s, t)
        P, gear, s, _ = self._cache[step]
        return P, gear, s

    @property
    def lengths(self) -> np.ndarray:
        """Signed lengths of the runs of constant gear (negative: reversing)."""
        if "runs" not in self._cache:
            out = []
            _, gear, s = self.sample()
            for g, d in zip(gear[:-1], np.diff(s)):
                if out and np.sign(out[-1]) == g:
                    out[-1] += g * d
                else:
                    out.append(g * d if d > 0 else g * 1e-12)
            self._cache["runs"] = np.array(out)
        return self._cache["runs"]

    @property
    def empty(self) -> bool:
        return bool(np.array_equal(self.q0, self.q1))

    @property
    def length(self) -> float:
        return float(self.sample()[2][-1])

    @property
    def word(self) -> str:
        return self.variant

    def end(self) -> np.ndarray:
        return self.q1.copy()

    def segments(self) -> dict:
        cp = self.path.chained
        return {"steer": "sinusoid-onestep" if self.variant == "onestep" else "sinusoid-polynomial",
                "frame": [float(v) for v in self.path.frame], "length": self.length, "cusps": self.cusps,
                "stages": [{"T": st.T, "omega": st.omega, "a0": st.a0, "a1": st.a1, "b0": st.b0,
                            "b": [float(v) for v in st.b]} for st in cp.stages]}


class ChainedSteering:
    """Local steering of a ``car-steer`` or ``trailers`` vehicle for the planner: candidates from
    the polynomial inputs, then the locally controllable one-step sinusoids at ``scales`` x 2 pi.

    A candidate whose footprint travels more than ``max_extent`` m plus three times the distance
    between the ends is skipped (a wide loop is never the piece the planner wants)."""

    name = "sinusoid-onestep"
    locally_controllable = True
    reversible = True
    #: pieces cannot be cut at any arc length (the shortcuts join their ends only)
    splittable = False

    def __init__(self, vehicle, max_extent: float = 60.0, scales=(1.0, 4.0, 0.25)):
        from nhplan.steering.chained import SinusoidSteering
        self.vehicle = vehicle
        self.chain = vehicle.chained_form()
        self.steer_column = vehicle.steer_column
        self.variants = (("polynomial", SinusoidSteering(self.chain, "polynomial")),) + tuple(
            ("onestep", SinusoidSteering(self.chain, "onestep", onestep_scale=2 * math.pi * k)) for k in scales)
        self.max_extent = float(max_extent)

    def candidates(self, a, b):
        """Local paths from ``a`` to ``b``, most direct first; a variant that leaves the chained
        form's domain or is singular is skipped. When only the steering angle differs, the one
        candidate turns the wheels in place."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if np.abs(np.delete(b - a, self.steer_column)).max() < 1e-12:
            yield self._in_place(a, b)
            return
        for name, st in self.variants:
            try:
                with np.errstate(all="ignore"):
                    sp = st.path(a, b)
                    if not sp.goal_error < 1e-8:
                        continue
                    p = ChainedPiece(self.vehicle, self.chain, sp, name)
                    ext = p.extent()
            except (NhplanError, np.linalg.LinAlgError, FloatingPointError, ValueError):
                continue
            if not math.isfinite(ext) or ext > self.max_extent + 3 * math.hypot(*(b[:2] - a[:2])):
                continue
            yield p

    def _in_place(self, a, b):
        return InPlacePiece(self.vehicle, a, b, self.steer_column)


class InPlacePiece(Gears):
    """The wheels turned at rest from ``q0``'s steering angle to ``q1``'s (the two differ in no
    other coordinate): speed 0, the steering rate constant over unit time, so only the steering
    column moves, linearly, and the inputs are one constant piece. Exact in closed form: the
    chained form's in-place path (``z2`` alone moving) is the same motion in another timing, at
    ~1.5 ms a piece through the chained maps where this costs microseconds.

    Examples
    --------
    >>> import nhplan
    >>> v = nhplan.Vehicle.preset("car-steer")
    >>> p = InPlacePiece(v, [1.0, 2.0, 0.3, 0.0], [1.0, 2.0, 0.3, 0.4], v.steer_column)
    >>> p.length, p.cusps, p.first_gear, p.input_pieces()[0][2].tolist()
    (0.0, 0, 0, [[0.0, 0.4]])
    """

    variant = "in-place"
    word = "in-place"
    #: the certificate's Picard nodes (a constant input: a line in the steering column)
    picard_nodes = 20
    lengths = np.zeros(0)
    length = 0.0
    duration = 1.0

    def __init__(self, vehicle, q0, q1, steer_column: int):
        self.vehicle, self.steer_column = vehicle, int(steer_column)
        self.q0 = np.asarray(q0, dtype=float).copy()
        self.q1 = np.asarray(q1, dtype=float).copy()
        if np.abs(np.delete(self.q1 - self.q0, self.steer_column)).max(initial=0.0) > 1e-12:
            raise NhplanError("an in-place piece turns the wheels only", entry="steering")
        self.path = self                      # the certificate asks a piece's path for its inputs

    @property
    def empty(self) -> bool:
        return bool(np.array_equal(self.q0, self.q1))

    @property
    def rate(self) -> float:
        return float(self.q1[self.steer_column] - self.q0[self.steer_column]) / self.duration

    def states_at(self, t) -> np.ndarray:
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration) / self.duration
        return self.q0[None, :] + t[:, None] * (self.q1 - self.q0)[None, :]

    def speed_at(self, t) -> np.ndarray:
        return np.zeros(np.shape(t))

    def extent(self) -> float:
        return 0.0                            # no footprint point moves

    def sample(self, step: float = 0.05):
        """Both ends (the footprint does not move; the certificate samples the steering)."""
        return np.stack([self.q0, self.q1]), np.ones(2, dtype=int), np.zeros(2)

    def input_pieces(self):
        """``[(0, duration, [[0, rate]])]``: speed 0, the steering rate constant."""
        return [(0.0, self.duration, np.array([[0.0, self.rate]]))]

    def end(self) -> np.ndarray:
        return self.q1.copy()

    def segments(self) -> dict:
        return {"steer": "in-place", "length": 0.0, "cusps": 0,
                "steer_start": float(self.q0[self.steer_column]), "steer_end": float(self.q1[self.steer_column])}
