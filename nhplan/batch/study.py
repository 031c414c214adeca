"""What a batch runs: scenarios (map files and their queries), vehicles, planner configurations,
seeds and a time limit, expanded into independent runs.

A run is identified by its :attr:`RunSpec.key`: the scenario's content hash, the query, the
vehicle, the planner configuration, the seed and the time limit. The results database is keyed on
it, so running the same study again skips what is done (resume).
"""

from __future__ import annotations

import glob
import hashlib
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from nhplan.errors import NhplanError

#: options of the ``nhplan`` planner configuration -> their type (the keywords of ``plan()``)
NHPLAN_OPTIONS = {"planner": str, "restarts": int, "optimize": bool, "cusp_cost": float, "margin": float,
                  "resolution": float, "rounds": int, "patience": int, "optimize_time": float,
                  "max_depth": int}
#: options of an ``ompl:NAME`` peer
OMPL_OPTIONS = {"simplify": bool}
#: map file suffixes a batch reads (a directory is searched for these)
MAP_SUFFIXES = (".yaml", ".yml", ".map", ".csv", ".svg")


class StudyError(NhplanError):
    """A study that cannot run: a scenario, vehicle, planner or option that is not valid."""


# ------------------------------------------------------------------------ planner configurations
@dataclass(frozen=True)
class PlannerConfig:
    """A planner and its options: ``nhplan`` (the pipeline) or ``ompl:NAME`` (an OMPL planner
    directly in the vehicle's Reeds-Shepp or Dubins space, the peer a user would try first).

    ``label`` is what the database and the report call it, e.g. ``nhplan:restarts=0``."""

    kind: str                        # "nhplan" | "ompl"
    options: tuple = ()              # ((name, value), ...), sorted
    planner: str = ""                # ompl: the OMPL planner key

    @property
    def label(self) -> str:
        head = "nhplan" if self.kind == "nhplan" else f"ompl:{self.planner}"
        opts = ",".join(f"{k}={_text(v)}" for k, v in self.options)
        return head + ((":" if self.kind == "nhplan" else ",") + opts if opts else "")

    @property
    def kwargs(self) -> dict:
        return dict(self.options)

    @property
    def anytime(self) -> bool:
        from nhplan.planning._ompl import PLANNERS
        return self.kind == "ompl" and PLANNERS[self.planner][1]


def _text(v) -> str:
    return ("true" if v else "false") if isinstance(v, bool) else f"{v:g}" if isinstance(v, float) else str(v)


def _value(text: str, typ, entry: str):
    """An option's value from text (never evaluated: parsed as the option's type)."""
    t = text.strip()
    try:
        if typ is bool:
            if t.lower() in ("true", "yes", "1", "on"):
                return True
            if t.lower() in ("false", "no", "0", "off"):
                return False
            raise ValueError
        if typ is int:
            return int(t)
        if typ is float:
            v = float(t)
            if v != v or v in (float("inf"), float("-inf")):
                raise ValueError
            return v
        if not t:
            raise ValueError
        return t
    except ValueError:
        raise StudyError(f"expected {typ.__name__}, got {text!r}", entry=entry) from None


def parse_planner(text: str, entry: str = "--planner") -> PlannerConfig:
    """``nhplan``, ``nhplan:restarts=0,planner=bitstar``, ``ompl:rrtconnect`` or
    ``ompl:rrtstar,simplify=true`` -> a :class:`PlannerConfig` (options checked, unknown ones refused).
    """
    from nhplan.planning._ompl import PLANNERS, check_planner
    if not isinstance(text, str) or not text.strip():
        raise StudyError("expected a planner configuration such as 'nhplan' or 'ompl:rrtconnect'", entry=entry)
    t = text.strip()
    head, _, rest = t.partition(":")
    if head == "nhplan":
        allowed, kind, planner = NHPLAN_OPTIONS, "nhplan", ""
        pairs = [p for p in rest.split(",") if p.strip()] if rest else []
    elif head == "ompl":
        name, *pairs = rest.split(",")
        try:
            planner = check_planner(name)
        except NhplanError:
            raise StudyError(f"unknown OMPL planner {name!r}; planners: {', '.join(PLANNERS)}", entry=entry) from None
        allowed, kind = OMPL_OPTIONS, "ompl"
    else:
        raise StudyError(f"unknown planner configuration {t!r}: expected nhplan[:OPTION=VALUE,...] or "
                         f"ompl:PLANNER[,simplify=true]", entry=entry)
    opts = {}
    for p in pairs:
        k, eq, v = p.partition("=")
        k = k.strip().replace("-", "_")
        if not eq:
            raise StudyError(f"expected OPTION=VALUE, got {p!r}", entry=entry)
        if k not in allowed:
            raise StudyError(f"unknown option {k!r} of {head}; options: {', '.join(allowed) or 'none'}", entry=entry)
        opts[k] = _value(v, allowed[k], f"{entry}: {k}")
    if kind == "nhplan" and "planner" in opts:
        try:
            opts["planner"] = check_planner(opts["planner"]) if opts["planner"] != "auto" else "auto"
        except NhplanError as e:
            raise StudyError(e.message, entry=f"{entry}: planner") from None
    return PlannerConfig(kind, tuple(sorted(opts.items())), planner)


# ------------------------------------------------------------------------ scenarios
@dataclass
class Scenario:
    """A map file, its content hash and the queries a study plans on it."""

    path: str
    digest: str
    spec: Any                                   # MapSpec
    queries: list = field(default_factory=list)  # [Query]

    @property
    def name(self) -> str:
        return os.path.basename(self.path)


def content_digest(paths) -> str:
    """SHA-256 (first 16 hex digits) over the bytes of the files a scenario is read from."""
    h = hashlib.sha256()
    for p in paths:
        with open(p, "rb") as fh:
            h.update(os.path.basename(p).encode() + b"\0")
            h.update(fh.read())
    return h.hexdigest()[:16]


def _sources(path: str, spec, scen: str | None) -> list[str]:
    """The files a map was read from: the map, a ROS map's image, a MovingAI map's scenarios, a
    Bench-MR world's queries."""
    out = [path]
    if path.lower().endswith((".yaml", ".yml")) and spec.world.grid is not None:
        from nhplan.spec import read_yaml
        doc = read_yaml(path)
        img = os.path.join(os.path.dirname(path), str(doc.get("image", ""))) if isinstance(doc, dict) else ""
        if os.path.isfile(img):
            out.append(img)
    extra = scen or (path + ".scen" if path.endswith(".map") and os.path.exists(path + ".scen") else None)
    if extra:
        out.append(extra)
    if spec.sidecar and os.path.exists(spec.sidecar):
        out.append(spec.sidecar)
    return out


def expand_paths(items) -> list[str]:
    """Map files from files, directories (their map files, sorted) and globs; refuses what matches none."""
    out = []
    for it in items:
        s = os.fspath(it)
        if os.path.isdir(s):
            found = sorted(os.path.join(s, f) for f in os.listdir(s) if f.lower().endswith(MAP_SUFFIXES)
                           and not f.lower().endswith(".scen") and os.path.isfile(os.path.join(s, f)))
            found = [f for f in found if not _is_sidecar(f)]
            if not found:
                raise StudyError(f"no map files ({', '.join(MAP_SUFFIXES)}) in this directory", file=s)
            out += found
        elif any(c in s for c in "*?["):
            found = sorted(f for f in glob.glob(s) if os.path.isfile(f) and not _is_sidecar(f))
            if not found:
                raise StudyError("no file matches this pattern", file=s)
            out += found
        else:
            out.append(s)
    seen, unique = set(), []
    for p in out:
        if os.path.abspath(p) not in seen:
            seen.add(os.path.abspath(p))
            unique.append(p)
    return unique


def _head_lines(path: str) -> list[str]:
    try:
        with open(path, "rb") as fh:
            return fh.read(4096).decode("utf-8", "replace").splitlines()
    except OSError:
        return []


def is_study_file(path: str) -> bool:
    """A batch file (``nhplan-batch:`` at the top)."""
    return path.lower().endswith((".yaml", ".yml")) and any(
        ln.startswith("nhplan-batch:") for ln in _head_lines(path))


def _is_sidecar(path: str) -> bool:
    """A YAML beside the maps that is not a map (a batch or vehicle file: neither ``nhplan:`` nor a
    ROS ``image:`` at the top)."""
    if not path.lower().endswith((".yaml", ".yml")):
        return False
    return not any(ln.startswith(("nhplan:", "image:")) for ln in _head_lines(path))


def select_queries(queries: list, limit: int | None, sample: int | None, sample_seed: int = 0) -> list:
    """The first ``limit`` queries, or ``sample`` of them drawn without replacement (fixed seed,
    kept in file order)."""
    qs = list(queries)
    if sample is not None and sample < len(qs):
        idx = np.sort(np.random.default_rng(sample_seed).choice(len(qs), size=sample, replace=False))
        qs = [qs[i] for i in idx]
    if limit is not None:
        qs = qs[:limit]
    return qs


def load_scenario(path: str, scen: str | None = None, limit: int | None = None, sample: int | None = None,
                  sample_seed: int = 0) -> Scenario:
    """Load and check one scenario (raises :class:`~nhplan.errors.NhplanError` naming the file)."""
    from nhplan.world import load_map, parse_scen
    spec = load_map(path)
    queries = spec.queries
    if scen is not None:
        grid = spec.world.grid
        if not path.endswith(".map") or grid is None:
            raise StudyError("--scen applies to MovingAI .map files", file=scen)
        if not os.path.exists(scen):
            raise StudyError("no such file", file=scen)
        queries = parse_scen(scen, grid.occupied.shape[0], grid.resolution)
    queries = select_queries(queries, limit, sample, sample_seed)
    if not queries:
        raise StudyError("the map has no queries (MovingAI: give --scen; format 1: add 'queries')", file=path)
    return Scenario(path, content_digest(_sources(path, spec, scen)), spec, queries)


# ------------------------------------------------------------------------ runs
@dataclass(frozen=True)
class RunSpec:
    """One run: everything a worker needs but the map (sent once per worker), and the key."""

    scenario: str            # the path as given
    digest: str
    query: str
    start: tuple             # world frame, the vehicle's state
    goal: tuple
    vehicle: str             # label: preset or file as given, or "map:<name>" for the map's default
    planner: PlannerConfig
    seed: int
    time_limit: float
    store_paths: bool = False

    @property
    def key(self) -> str:
        return "|".join((self.digest, self.query, self.vehicle, self.planner.label, str(self.seed),
                         f"{self.time_limit:g}"))


@dataclass
class Study:
    """A batch: scenarios x vehicles x planner configurations x seeds, one time limit per run.

    ``vehicles`` holds labels (presets or vehicle files); ``None`` stands for each map's own
    vehicle. Build one with :func:`make_study` or :func:`load_study`."""

    scenarios: list
    vehicles: list
    planners: list
    seeds: list
    time_limit: float = 5.0
    store_paths: bool = False
    name: str = "nhplan batch"
    skipped: list = field(default_factory=list)   # (vehicle, planner, why): combinations not run
    _vehicles: dict = field(default_factory=dict, repr=False)

    def vehicle(self, label: str, scenario: Scenario):
        """The Vehicle of a label (``map:NAME``: the scenario's own)."""
        if label.startswith("map:"):
            return scenario.spec.default_vehicle()
        return self._vehicles[label]

    def runs(self) -> list[RunSpec]:
        """Every run, in a fixed order (scenario, query, vehicle, planner, seed)."""
        out = []
        for sc in self.scenarios:
            for vlabel in self.vehicles:
                label = vlabel or f"map:{sc.spec.default_vehicle().name}"
                veh = self.vehicle(label, sc)
                states = []
                for q in sc.queries:
                    try:
                        states.append(q.states(veh))
                    except NhplanError:       # an ill-formed query for this vehicle: an invalid-start row
                        states.append(None)
                for pc in self.planners:
                    if not _supports(pc, veh):
                        continue
                    for q, st in zip(sc.queries, states):
                        s0, g0 = st if st is not None else (np.asarray(q.start), np.asarray(q.goal))
                        for seed in self.seeds:
                            out.append(RunSpec(sc.path, sc.digest, q.name, tuple(map(float, s0)),
                                               tuple(map(float, g0)), label, pc, int(seed),
                                               float(self.time_limit), self.store_paths))
        return out


def _supports(pc: PlannerConfig, vehicle) -> bool:
    return pc.kind == "nhplan" or vehicle.model in ("car", "dubins")


def make_study(scenarios, *, vehicles=(None,), planners=("nhplan",), seeds=(0,), time_limit: float = 5.0,
               scen: str | None = None, limit: int | None = None, sample: int | None = None,
               store_paths: bool = False, name: str = "nhplan batch") -> Study:
    """Load and check everything a batch needs before its first run.

    Parameters
    ----------
    scenarios : list of str
        Map files, directories or globs (any format :func:`nhplan.load_map` reads).
    vehicles : list of str or None
        Presets or vehicle files; ``None``: each map's own vehicle.
    planners : list of str or PlannerConfig
        ``nhplan[:OPTION=VALUE,...]``, ``ompl:PLANNER`` (see :func:`parse_planner`).
    seeds : list of int
    time_limit : float
        Seconds per run (a run still going at ``time_limit`` + a grace period is killed).
    scen, limit, sample
        MovingAI scenario file; the first ``limit`` queries, or ``sample`` drawn at random (fixed seed).

    Raises
    ------
    NhplanError
        One line naming the file or option and the problem; nothing has run.
    """
    from nhplan.planning.pipeline import check_arguments, steering_for
    from nhplan.vehicles import load_vehicle
    if not scenarios:
        raise StudyError("give at least one scenario (a map file, a directory or a glob)", entry="SCENARIO")
    if not time_limit > 0 or time_limit > 86400:
        raise StudyError(f"expected a time limit in (0, 86400] s, got {time_limit}", entry="--time")
    for n, what in ((limit, "--limit"), (sample, "--sample")):
        if n is not None and (int(n) != n or n < 1):
            raise StudyError(f"expected a whole number >= 1, got {n}", entry=what)
    seeds = [int(s) for s in seeds]
    if not seeds or any(s < 0 or s > 2 ** 31 - 1 for s in seeds) or len(set(seeds)) != len(seeds):
        raise StudyError(f"expected distinct seeds in 0..2^31-1, got {seeds}", entry="--seeds")
    pcs = [p if isinstance(p, PlannerConfig) else parse_planner(p) for p in planners]
    if len({p.label for p in pcs}) != len(pcs):
        raise StudyError("a planner configuration is given twice", entry="--planner")
    vehicles = list(vehicles) or [None]
    study = Study([], vehicles, pcs, seeds, float(time_limit), store_paths, name)
    for v in vehicles:
        if v is not None:
            veh = load_vehicle(v)
            steering_for(veh)
            study._vehicles[v] = veh
    paths = expand_paths(scenarios)
    if scen is not None and len(paths) != 1:
        raise StudyError("--scen goes with exactly one MovingAI map", entry="--scen")
    for p in paths:
        sc = load_scenario(p, scen, limit, sample)
        study.scenarios.append(sc)
    # the options and vehicles are checked once, on the first query, before anything runs
    for sc in study.scenarios:
        for v in vehicles:
            veh = study.vehicle(v, sc) if v is not None else sc.spec.default_vehicle()
            steering_for(veh)
            for pc in pcs:
                if not _supports(pc, veh):
                    why = f"{pc.label} plans in the Reeds-Shepp/Dubins space; {veh.name} is a {veh.model}"
                    if (veh.name, pc.label, why) not in study.skipped:
                        study.skipped.append((veh.name, pc.label, why))
                    continue
                if pc.kind == "ompl":
                    from nhplan.planning._ompl import check_planner
                    try:
                        check_planner(pc.planner, "dubins" if veh.model == "dubins" else "rs")
                    except NhplanError as e:
                        raise StudyError(e.message, entry=f"--planner {pc.label}") from None
                    continue
                q = sc.queries[0]
                try:
                    s0, g0 = q.states(veh)
                except NhplanError:
                    continue
                kw = pc.kwargs
                try:
                    check_arguments(veh, s0, g0, time_limit=time_limit, seed=seeds[0],
                                    resolution=kw.get("resolution", 0.05), margin=kw.get("margin"),
                                    cusp_cost=kw.get("cusp_cost"), restarts=kw.get("restarts", 2),
                                    planner=kw.get("planner", "auto"))
                except NhplanError as e:
                    if e.entry in ("start", "goal") or (e.entry or "").startswith(("start[", "goal[")):
                        continue        # a query problem: its row says so
                    raise StudyError(e.message, entry=f"--planner {pc.label}: {e.entry}") from None
    if not study.runs():
        raise StudyError("nothing to run: every planner was skipped for every vehicle ("
                         + "; ".join(w for _, _, w in study.skipped) + ")", entry="--planner")
    return study


# ------------------------------------------------------------------------ batch files
STUDY_KEYS = ("nhplan-batch", "name", "scenarios", "vehicles", "planners", "seeds", "time", "store_paths")
SCENARIO_KEYS = ("maps", "scen", "limit", "sample")


def load_study(path: str, **overrides) -> Study:
    """A batch file (YAML, ``nhplan-batch: 1``)::

        nhplan-batch: 1
        name: parking study
        scenarios:
          - maps: [maps/parking.yaml, maps/deadend.yaml]
          - maps: streets/Berlin_0_256.map
            scen: streets/Berlin_0_256.map.scen
            sample: 200
        vehicles: [car]                # presets or vehicle files; omitted: each map's own
        planners: [nhplan, "nhplan:restarts=0", "ompl:rrtconnect"]
        seeds: [0, 1, 2]               # or a count: 3
        time: 10
        store_paths: false

    Paths are relative to the batch file. Unknown keys are errors, as in map files.
    """
    from nhplan.spec import mapping, read_yaml
    doc = read_yaml(path, StudyError)
    base = os.path.dirname(os.path.abspath(path))
    try:
        d = mapping(doc, "", STUDY_KEYS, required=("nhplan-batch", "scenarios"), err=StudyError)
        if d["nhplan-batch"] != 1:
            raise StudyError(f"unsupported version {d['nhplan-batch']!r}; expected 1", entry="nhplan-batch")
        scs = d["scenarios"]
        if not isinstance(scs, list) or not scs:
            raise StudyError("expected a list of scenario sets", entry="scenarios")

        def rel(p, entry):
            if not isinstance(p, str) or not p:
                raise StudyError(f"expected a file name, got {p!r}", entry=entry)
            return p if os.path.isabs(p) else os.path.join(base, p)
        sets = []
        for i, s in enumerate(scs):
            e = f"scenarios[{i}]"
            if isinstance(s, str):
                s = {"maps": s}
            s = mapping(s, e, SCENARIO_KEYS, required=("maps",), err=StudyError)
            maps = s["maps"] if isinstance(s["maps"], list) else [s["maps"]]
            for k in ("limit", "sample"):
                if k in s and (not isinstance(s[k], int) or isinstance(s[k], bool) or s[k] < 1):
                    raise StudyError(f"expected a whole number >= 1, got {s[k]!r}", entry=f"{e}.{k}")
            sets.append(([rel(m, f"{e}.maps") for m in maps],
                         rel(s["scen"], f"{e}.scen") if "scen" in s else None, s.get("limit"), s.get("sample")))
        vehicles = d.get("vehicles", [None])
        if not isinstance(vehicles, list) or not vehicles:
            raise StudyError("expected a list of presets or vehicle files", entry="vehicles")
        vehicles = [v if v is None or not (v.endswith((".yaml", ".yml"))) else rel(v, "vehicles") for v in vehicles]
        planners = d.get("planners", ["nhplan"])
        if not isinstance(planners, list) or not planners:
            raise StudyError("expected a list of planner configurations", entry="planners")
        planners = [parse_planner(p, f"planners[{i}]") for i, p in enumerate(planners)]
        seeds = d.get("seeds", 1)
        if isinstance(seeds, int) and not isinstance(seeds, bool):
            if seeds < 1:
                raise StudyError(f"expected a count >= 1 or a list of seeds, got {seeds}", entry="seeds")
            seeds = list(range(seeds))
        if not isinstance(seeds, list) or not all(isinstance(x, int) and not isinstance(x, bool) for x in seeds):
            raise StudyError("expected a count or a list of whole numbers", entry="seeds")
        time_limit = d.get("time", 5.0)
        if isinstance(time_limit, bool) or not isinstance(time_limit, (int, float)):
            raise StudyError(f"expected seconds, got {time_limit!r}", entry="time")
        name = str(d.get("name", os.path.splitext(os.path.basename(path))[0]))
        store = bool(d.get("store_paths", False))
    except NhplanError as e:
        raise e.within(file=path) from None
    kw = dict(vehicles=vehicles, planners=planners, seeds=seeds, time_limit=float(time_limit), store_paths=store,
              name=name)
    kw.update({k: v for k, v in overrides.items() if v is not None})
    study = None
    for maps, scen, limit, sample in sets:
        part = make_study(maps, scen=scen, limit=limit, sample=sample, **kw)
        if study is None:
            study = part
        else:
            have = {x.digest for x in study.scenarios}
            study.scenarios += [s for s in part.scenarios if s.digest not in have]
            study.skipped += [s for s in part.skipped if s not in study.skipped]
            study._vehicles.update(part._vehicles)
    return study
