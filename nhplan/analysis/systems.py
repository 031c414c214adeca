"""Control systems x' = f(x) + sum_i g_i(x) u_i given symbolically (sympy), by name or from a file.

A :class:`System` is a small contract: state symbols and names, input names,
the input vector fields ``g_i`` (sympy column matrices), an optional drift
``f``, which states are angles, a regular default point, and notes.

Names (thesis chapters 5 and 6): ``unicycle``, ``car``, ``dubins``, ``car-steer``
(rear-wheel drive; ``car-steer:front`` is the thesis' front-wheel drive),
``trailers:N``, ``trailers-steer:N`` (eq. 5.10), ``hopper`` (§5.3), ``rolling-sphere``
(eq. 6.11), ``chained:n``, ``brockett:m`` (eq. 6.3), ``nilpotent:k`` (Theorem 6.1).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from nhplan.errors import NhplanError


@dataclass
class System:
    """A control-affine system.

    Attributes
    ----------
    name : str
    x : tuple of sympy.Symbol
        The states.
    fields : list of sympy.Matrix
        Input vector fields ``g_i``, each ``(n, 1)``.
    drift : sympy.Matrix or None
        ``f`` (``(n, 1)``); None for a driftless system.
    state_names, input_names : tuple of str
    angle_states : tuple of int
        Indices of states given in degrees on the command line.
    point : tuple of float
        A regular configuration used when none is given (radians).
    notes : list of str
    """

    name: str
    x: tuple
    fields: list
    drift: object = None
    state_names: tuple = ()
    input_names: tuple = ()
    angle_states: tuple = ()
    point: tuple = ()
    notes: list = field(default_factory=list)
    description: str = ""

    @property
    def n(self) -> int:
        return len(self.x)

    @property
    def m(self) -> int:
        return len(self.fields)

    def __post_init__(self):
        if not self.state_names:
            self.state_names = tuple(str(s) for s in self.x)
        if not self.input_names:
            self.input_names = tuple(f"u{i + 1}" for i in range(len(self.fields)))
        if not self.point:
            self.point = (0.0,) * len(self.x)


def _col(*entries):
    import sympy as sp
    return sp.Matrix([[sp.sympify(e)] for e in entries])


def unicycle(name="unicycle"):
    import sympy as sp
    x, y, th = sp.symbols("x y yaw")
    return System(name, (x, y, th), [_col(sp.cos(th), sp.sin(th), 0), _col(0, 0, 1)],
                  input_names=("v", "omega"), angle_states=(2,),
                  description="unicycle / Reeds-Shepp car at the rear axle: x' = cos(yaw) v, y' = sin(yaw) v, "
                              "yaw' = omega")


def car_steer(front: bool = False, l: float = 2.7):
    import sympy as sp
    x, y, th, phi = sp.symbols("x y yaw steer")
    if front:   # thesis eq. 6.6: the front wheels drive
        g1 = _col(sp.cos(th) * sp.cos(phi), sp.sin(th) * sp.cos(phi), sp.sin(phi) / l, 0)
    else:
        g1 = _col(sp.cos(th), sp.sin(th), sp.tan(phi) / l, 0)
    return System("car-steer:front" if front else "car-steer", (x, y, th, phi), [g1, _col(0, 0, 0, 1)],
                  input_names=("v", "steer_rate"), angle_states=(2, 3), point=(0.0, 0.0, 0.0, 0.2),
                  description=f"car with the steering angle as a state ({'front' if front else 'rear'}-wheel "
                              f"drive, wheelbase {l:g} m)")


def trailers(N: int, steer: bool = False, l: float = 1.0, d: float = 1.0):
    """A car towing ``N`` trailers hitched at the axle centres (hitch lengths ``d``).

    ``steer=False``: the planning vehicle, state (x, y, yaw, trailer1_yaw ...), inputs
    (v, turn rate). ``steer=True``: thesis eq. 5.10, state (x, y, steer, yaw, trailer yaws ...)
    with inputs (v, steering rate).
    """
    import sympy as sp
    if N < 1:
        raise NhplanError(f"needs at least one trailer, got {N}", entry="system")
    x, y = sp.symbols("x y")
    th = (sp.Symbol("yaw"),) + tuple(sp.Symbol(f"trailer{i}_yaw") for i in range(1, N + 1))
    from nhplan.vehicles import trailer_yaw_rates
    hitches = list(d) if isinstance(d, (list, tuple)) else [d] * N
    rates = trailer_yaw_rates(th, hitches, lambda a: (sp.sin(a), sp.cos(a)))
    point_tr = tuple(0.1 * ((-1) ** i) * (i + 1) for i in range(N))
    if steer:
        phi = sp.Symbol("steer")
        X = (x, y, phi) + th
        g1 = _col(sp.cos(th[0]), sp.sin(th[0]), 0, sp.tan(phi) / l, *rates)
        g2 = _col(0, 0, 1, *([0] * (N + 1)))
        pt = (0.0, 0.0, 0.2, 0.0) + _abs(point_tr)
        return System(f"trailers-steer:{N}", X, [g1, g2], input_names=("v", "steer_rate"),
                      angle_states=tuple(range(2, N + 4)), point=pt,
                      description=f"car with steering angle towing {N} trailer(s) (thesis eq. 5.10)")
    X = (x, y) + th
    g1 = _col(sp.cos(th[0]), sp.sin(th[0]), 0, *rates)
    g2 = _col(0, 0, 1, *([0] * N))
    return System(f"trailers:{N}", X, [g1, g2], input_names=("v", "omega"), angle_states=tuple(range(2, N + 3)),
                  point=(0.0, 0.0, 0.0) + _abs(point_tr),
                  description=f"car towing {N} trailer(s) hitched at the axle centres (hitch "
                              f"{', '.join(f'{v:g}' for v in (d if isinstance(d, (list, tuple)) else [d]))} m)")


def _abs(rel):
    """Absolute trailer yaws from relative hitch angles (each relative to the body in front)."""
    out, a = [], 0.0
    for r in rel:
        a -= r
        out.append(a)
    return tuple(out)


def hopper(ml: float = 1.0):
    import sympy as sp
    psi, l, th = sp.symbols("psi l theta")
    k = ml * (l + 1) ** 2
    return System("hopper", (psi, l, th), [_col(1, 0, -k / (1 + k)), _col(0, 1, 0)],
                  state_names=("leg_angle", "leg_extension", "body_angle"), input_names=("leg_rate", "extension_rate"),
                  angle_states=(0, 2),
                  description=f"hopping robot in flight (thesis §5.3): leg angle and extension driven, the body "
                              f"turns by conservation of angular momentum (leg mass {ml:g})")


def rolling_sphere(rho: float = 1.0):
    import sympy as sp
    uf, vf, uo, vo, psi = sp.symbols("u_f v_f u_o v_o psi")
    g1 = _col(1, 0, rho * sp.cos(psi), -rho * sp.sin(psi), 0)
    g2 = _col(0, 1 / sp.cos(uf), -rho * sp.sin(psi), -rho * sp.cos(psi), -sp.tan(uf))
    return System("rolling-sphere", (uf, vf, uo, vo, psi), [g1, g2], input_names=("omega1", "omega2"),
                  angle_states=(0, 1, 4), point=(0.1, 0.0, 0.0, 0.0, 0.2),
                  description=f"spherical finger (radius {rho:g}) rolling on a plane (thesis eq. 6.11)")


def chained(n: int):
    import sympy as sp
    if n < 2:
        raise NhplanError(f"chained:n needs n >= 2, got {n}", entry="system")
    z = sp.symbols(f"z1:{n + 1}")
    g1 = _col(1, 0, *z[1:n - 1])
    g2 = _col(0, 1, *([0] * (n - 2)))
    return System(f"chained:{n}", z, [g1, g2], input_names=("v1", "v2"),
                  description=f"chained form with {n} states: z1' = v1, z2' = v2, z_k' = z_(k-1) v1")


def chained_canonical(m: int = 3, k: int = 2):
    """The chained canonical system of the thesis (eq. 6.9, Theorem 6.5) with ``m`` inputs and
    every chain ``k`` levels deep.

    States: ``h0_p`` (``h0_p' = u_p``); for each pair ``i < j`` the shared first level
    ``h1_ij' = h0_i u_j`` (the direction of ``[X_i, X_j]``), then two chains,
    ``hl_ij' = h(l-1)_ij u_i`` and ``hl_ji' = h(l-1)_ji u_j`` for ``l = 2 .. k`` (the directions of
    ``ad_(X_i)^l X_j`` and ``ad_(X_j)^l X_i``), with ``h1_ji = h1_ij``. ``m = 2`` is eq. 6.8.
    """
    import sympy as sp
    if m < 2 or k < 1:
        raise NhplanError(f"chained-canonical:m,k needs m >= 2 inputs and k >= 1 levels, got {m},{k}",
                          entry="system")
    h0 = [sp.Symbol(f"h0_{p + 1}") for p in range(m)]
    names = list(h0)
    rows = [[1 if q == p else 0 for q in range(m)] for p in range(m)]   # rows[state][input]
    for i in range(m):
        for j in range(i + 1, m):
            h1 = sp.Symbol(f"h1_{i + 1}{j + 1}")
            names.append(h1)
            rows.append([h0[i] if q == j else 0 for q in range(m)])
            for drive, tag in ((i, f"{i + 1}{j + 1}"), (j, f"{j + 1}{i + 1}")):
                prev = h1
                for lvl in range(2, k + 1):
                    h = sp.Symbol(f"h{lvl}_{tag}")
                    names.append(h)
                    rows.append([prev if q == drive else 0 for q in range(m)])
                    prev = h
    fields = [_col(*[r[q] for r in rows]) for q in range(m)]
    return System(f"chained-canonical:{m},{k}", tuple(names), fields,
                  input_names=tuple(f"u{p + 1}" for p in range(m)),
                  description=f"chained canonical system (thesis eq. 6.9): {m} inputs, chains {k} levels deep")


def _two_ints(name, arg, default):
    parts = (arg or default).split(",")
    if len(parts) != 2:
        raise NhplanError(f"{name} needs two integers 'm,k' after ':', got {arg!r}", entry="system")
    return [_int_arg(name, v) for v in parts]


def brockett(m: int):
    import sympy as sp
    if m < 2:
        raise NhplanError(f"brockett:m needs m >= 2 inputs, got {m}", entry="system")
    xs = list(sp.symbols(f"x1:{m + 1}"))
    pairs = [(i, j) for i in range(m) for j in range(i + 1, m)]
    xij = [sp.Symbol(f"x{i + 1}{j + 1}") for i, j in pairs]
    fields = []
    for k in range(m):
        e = [1 if i == k else 0 for i in range(m)]
        # x_ij' = x_i u_j (i < j): the field of input k has x_i in row (i, k)
        e += [xs[i] if j == k else 0 for i, j in pairs]
        fields.append(_col(*e))
    return System(f"brockett:{m}", tuple(xs + xij), fields,
                  description=f"Brockett's canonical first-degree system with {m} inputs (thesis eq. 6.3)")


def nilpotent(k: int):
    from nhplan.analysis.hall import grayson_grossman
    if k < 1:
        raise NhplanError(f"nilpotent:k needs k >= 1, got {k}", entry="system")
    h, X1, X2, _ = grayson_grossman(k)
    return System(f"nilpotent:{k}", tuple(h), [X1, X2],
                  description=f"Grayson-Grossman fields generating the free nilpotent Lie algebra of order {k} "
                              f"(thesis Theorem 6.1)")


def _int_arg(name, arg):
    try:
        v = int(arg)
    except (TypeError, ValueError):
        raise NhplanError(f"{name} needs an integer after ':', got {arg!r}", entry="system") from None
    return v


SYSTEMS = {
    "unicycle": lambda a: unicycle(),
    "car": lambda a: _renamed(unicycle(), "car", "Reeds-Shepp car (x, y, yaw): forwards and backwards"),
    "dubins": lambda a: _dubins(),
    "car-steer": lambda a: car_steer(front=(a == "front")),
    "trailers": lambda a: trailers(_int_arg("trailers", a or "1")),
    "trailers-steer": lambda a: trailers(_int_arg("trailers-steer", a or "1"), steer=True),
    "hopper": lambda a: hopper(),
    "rolling-sphere": lambda a: rolling_sphere(),
    "chained": lambda a: chained(_int_arg("chained", a or "4")),
    "brockett": lambda a: brockett(_int_arg("brockett", a or "2")),
    "chained-canonical": lambda a: chained_canonical(*_two_ints("chained-canonical", a, "3,2")),
    "nilpotent": lambda a: nilpotent(_int_arg("nilpotent", a or "3")),
}


def _renamed(s, name, desc):
    s.name, s.description = name, desc
    return s


def _dubins():
    s = _renamed(unicycle(), "dubins", "Dubins car (x, y, yaw): forwards only")
    s.notes.append("forward only (v > 0): the rank condition gives accessibility; it does not make the "
                   "system small-time locally controllable, and sideways steps need loops")
    return s


def system_for_vehicle(vehicle) -> System:
    """The analysis system of a planning :class:`~nhplan.vehicles.Vehicle` (its own wheelbase, hitches)."""
    if vehicle.model in ("car", "dubins"):
        return SYSTEMS[vehicle.model](None)
    if vehicle.model == "car-steer":
        return car_steer(l=vehicle.wheelbase)
    return trailers(len(vehicle.trailers), d=[t.hitch for t in vehicle.trailers])


def system_names() -> list[str]:
    return ["unicycle", "car", "dubins", "car-steer", "car-steer:front", "trailers:N", "trailers-steer:N",
            "hopper", "rolling-sphere", "chained:n", "chained-canonical:m,k", "brockett:m", "nilpotent:k"]


def get_system(name: str) -> System:
    """A system by name (``trailers:3``) or from a YAML file of vector fields."""
    if os.path.exists(name) or name.endswith((".yaml", ".yml")):
        return load_system_file(name)
    base, _, arg = name.partition(":")
    if base not in SYSTEMS:
        raise NhplanError(f"unknown system {name!r}; systems: {', '.join(system_names())}, or a YAML file",
                          entry="system")
    if arg and base in ("unicycle", "car", "dubins", "hopper", "rolling-sphere"):
        raise NhplanError(f"system {base!r} takes no ':' argument", entry="system")
    if base == "car-steer" and arg not in ("", "front", "rear"):
        raise NhplanError(f"car-steer takes ':front' or ':rear', got {arg!r}", entry="system")
    _check_dimension(base, arg)
    return SYSTEMS[base](arg or None)


#: the most states a named system may have (its fields are built symbolically)
MAX_SYSTEM_STATES = 64


def _check_dimension(base: str, arg: str | None) -> None:
    """Refuse, before any symbolic work, families whose state dimension would exceed
    :data:`MAX_SYSTEM_STATES` (building trailers:1000 or nilpotent:50 would not finish)."""
    from nhplan.analysis.hall import witt_dimension
    if base in ("trailers", "trailers-steer"):
        N = _int_arg(base, arg or "1")
        n = N + (4 if base == "trailers-steer" else 3)
    elif base == "chained":
        n = _int_arg(base, arg or "4")
    elif base == "brockett":
        m = _int_arg(base, arg or "2")
        n = m + m * (m - 1) // 2
    elif base == "nilpotent":
        k = _int_arg(base, arg or "3")
        n = sum(witt_dimension(2, L) for L in range(1, min(max(k, 1), 40) + 1))
    elif base == "chained-canonical":
        m, k = _two_ints(base, arg, "3,2")
        n = m + (m * (m - 1) // 2) * (2 * max(k, 1) - 1)
    else:
        return
    if n > MAX_SYSTEM_STATES:
        raise NhplanError(f"{base}:{arg} would have {n:,} states; at most {MAX_SYSTEM_STATES}", entry="system")


def load_system_file(path: str) -> System:
    """A user's system from YAML::

        states: [x, y, theta]            # names (become sympy symbols)
        angles: [theta]                  # optional: states given in degrees on the command line
        parameters: {l: 2.5}             # optional: substituted into the expressions
        inputs:                          # input name -> field, one expression per state
          v: [cos(theta), sin(theta), tan(0.3)/l]
          w: [0, 0, 1]
        drift: [0, 0, 0]                 # optional
        point: [0, 0, 0]                 # optional default configuration (radians)
    """
    import sympy as sp
    from nhplan.expr import check_name, to_sympy
    from nhplan.spec import mapping, number, numbers, read_yaml
    doc = read_yaml(path)
    try:
        doc = mapping(doc, "", ["states", "angles", "parameters", "inputs", "drift", "point", "name"],
                      required=["states", "inputs"])
        if not isinstance(doc["states"], list) or not doc["states"]:
            raise NhplanError("expected a non-empty list of state names", entry="states")
        states = [check_name(s, f"states[{i}]") for i, s in enumerate(doc["states"])]
        if len(set(states)) != len(states):
            raise NhplanError("needs distinct state names", entry="states")
        if len(states) > 64:
            raise NhplanError(f"at most 64 states, got {len(states)}", entry="states")
        syms = tuple(sp.Symbol(s) for s in states)
        local = dict(zip(states, syms))
        params = doc.get("parameters") or {}
        if not isinstance(params, dict):
            raise NhplanError("must be a mapping name -> number", entry="parameters")
        for k, v in params.items():
            name = check_name(k, "parameters")
            if name in local:
                raise NhplanError(f"{name!r} is also a state", entry=f"parameters.{name}")
            local[name] = sp.Float(number(v, f"parameters.{name}"))

        def vec(v, entry):
            if not isinstance(v, (list, tuple)) or len(v) != len(states):
                raise NhplanError(f"needs {len(states)} expressions (one per state)", entry=entry)
            return sp.Matrix([[to_sympy(e, local, f"{entry}[{i}]")] for i, e in enumerate(v)])

        inputs = doc["inputs"]
        if not isinstance(inputs, dict) or not inputs:
            raise NhplanError("must map input names to vector fields", entry="inputs")
        for k in inputs:
            check_name(k, "inputs")
        fields = [vec(v, f"inputs.{k}") for k, v in inputs.items()]
        drift = vec(doc["drift"], "drift") if doc.get("drift") is not None else None
        angles = doc.get("angles") or []
        if not isinstance(angles, list):
            raise NhplanError("expected a list of state names", entry="angles")
        for a in angles:
            if a not in states:
                raise NhplanError(f"{a!r} is not a state", entry="angles")
        point = doc.get("point")
        if point is not None:
            point = tuple(numbers(point, "point", len(states)))
        name = doc.get("name")
        if name is not None and not isinstance(name, (str, int, float)):
            raise NhplanError("expected a name", entry="name")
    except NhplanError as e:
        raise e.within(path) from None
    return System(str(doc.get("name") or os.path.splitext(os.path.basename(path))[0]), syms, fields, drift,
                  tuple(states), tuple(str(k) for k in inputs), tuple(states.index(a) for a in angles),
                  point or (), description=f"user system from {path}")


__all__ = ["System", "get_system", "load_system_file", "system_names", "SYSTEMS"]
