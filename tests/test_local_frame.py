"""Maps far from the origin are planned in a local frame: the same scene at 4.5e9 m (as TPCAP
publishes some cases) gives the same path, translated, to 1e-6 m.

A double has 2**-20 m (9.5e-7 m) of resolution at 4.5e9 m, so the far file can hold the near
scene exactly only when the near coordinates lie on that grid: the tests snap the shipped case to
it (moving no coordinate by more than 4.8e-7 m) and translate the snapped case. Both files then
describe exactly the same scene, and each is planned in a fresh process (OMPL's random stream is
seeded once per process).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from conftest import DATA, MAPS

OFF = 4.5e9
GRID = 2.0 ** -20          # the spacing of doubles between 2**32 and 2**33


def _snap(v):
    return [round(x / GRID) * GRID for x in v]


def _tpcap_pair(case: int, tmp_path):
    V = [float(t) for t in (DATA / "tpcap" / f"Case{case}.csv").read_text().replace("\n", ",").split(",")
         if t.strip()]
    n = int(V[6])
    xy = [0, 1, 3, 4] + list(range(7 + n, len(V)))
    near = list(V)
    for i in xy:
        near[i] = round(V[i] / GRID) * GRID
    far = list(near)
    for i in xy:
        far[i] = near[i] + OFF
        assert far[i] - OFF == near[i]           # exact: the far file holds the same scene
    paths = []
    for name, vals in (("near", near), ("far", far)):
        p = tmp_path / f"case{case}-{name}.csv"
        p.write_text(",".join(repr(v) for v in vals) + "\n")
        paths.append(p)
    return paths


def _plan_json(map_path, out, extra=()):
    r = subprocess.run([sys.executable, "-m", "nhplan", "-q", "plan", "--map", str(map_path), "--seed", "1",
                        "--time", "20", "--restarts", "0", "--json", str(out), *extra],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode in (0, 1), r.stderr
    return json.loads(out.read_text())


def _compare(near, far):
    assert near["status"] == far["status"] == "solved"
    A, B = np.array(near["samples"]), np.array(far["samples"])
    assert A.shape == B.shape
    assert np.abs(B[:, :2] - OFF - A[:, :2]).max() <= 1e-6
    assert np.abs(B[:, 2] - A[:, 2]).max() <= 1e-9
    assert far["frame_offset"][0] > 4e9 and abs((near.get("frame_offset") or [0])[0]) < 1e4
    assert near["metrics"]["cusps"] == far["metrics"]["cusps"]
    assert far["metrics"]["length"] == pytest.approx(near["metrics"]["length"], abs=1e-6)


@pytest.fixture(scope="module")
def tpcap_far_results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("far")
    jobs = []
    for case in range(1, 11):
        near, far = _tpcap_pair(case, tmp)
        jobs += [(near, tmp / f"{case}-near.json"), (far, tmp / f"{case}-far.json")]
    with ThreadPoolExecutor(2) as ex:
        docs = list(ex.map(lambda j: _plan_json(*j), jobs))
    return {case: (docs[2 * (case - 1)], docs[2 * (case - 1) + 1]) for case in range(1, 11)}


@pytest.mark.parametrize("case", range(1, 11))
def test_tpcap_case_far_from_the_origin_gives_the_same_path(tpcap_far_results, case):
    near, far = tpcap_far_results[case]
    _compare(near, far)
    # the output is in the file's frame: the path starts at the far file's start
    assert far["samples"][0][0] == pytest.approx(far["start"][0], abs=1e-6) and far["start"][0] > 4e9


def test_format1_map_far_from_the_origin(tmp_path):
    import yaml
    doc = yaml.safe_load((MAPS / "parking.yaml").read_text())

    def shift(p):
        return [round(p[0] / GRID) * GRID + OFF, round(p[1] / GRID) * GRID + OFF] + list(p[2:])

    def snap(p):
        return [round(p[0] / GRID) * GRID, round(p[1] / GRID) * GRID] + list(p[2:])

    def moved(f):
        d = json.loads(json.dumps(doc))
        b = d["bounds"]
        d["bounds"] = f([b[0], b[1]])[:2] + f([b[2], b[3]])[:2]
        for o in d.get("obstacles", []):
            if "polygon" in o:
                o["polygon"] = [f(v) for v in o["polygon"]]
            elif "rectangle" in o:
                o["rectangle"]["center"] = f(o["rectangle"]["center"])
            else:
                o["circle"]["center"] = f(o["circle"]["center"])
        for q in d["queries"]:
            q["start"], q["goal"] = f(q["start"]), f(q["goal"])
        return d

    near_p, far_p = tmp_path / "near.yaml", tmp_path / "far.yaml"
    near_p.write_text(yaml.safe_dump(moved(snap)))
    far_p.write_text(yaml.safe_dump(moved(shift)))
    docs = [_plan_json(p, tmp_path / f"{p.stem}.json", ("--query", "park")) for p in (near_p, far_p)]
    _compare(*docs)
    # --start/--goal are read in the file's frame too
    q = moved(shift)["queries"][0]
    fmt = lambda p: f"{p[0]!r},{p[1]!r},{p[2]!r}"          # noqa: E731
    cli = _plan_json(far_p, tmp_path / "cli.json", ("--start", fmt(q["start"]), "--goal", fmt(q["goal"])))
    assert cli["status"] == "solved" and abs(cli["samples"][-1][0] - q["goal"][0]) < 1e-6


def test_headings_beyond_pi_are_wrapped(write_map):
    from nhplan.planning import plan
    from nhplan.world import load_map
    path = write_map("""
        nhplan: 1
        bounds: [0, 0, 40, 20]
        queries:
          - {name: q, start: [5, 10, 1.0e+300], goal: [35, 10, 7200]}
    """)
    spec = load_map(path)
    q = spec.queries[0]
    veh = spec.default_vehicle()
    s, g = q.states(veh)
    assert -math.pi <= s[2] < math.pi and g[2] == pytest.approx(0.0, abs=1e-9)
    r = plan(spec.world, veh, s, g, time_limit=5, seed=0, restarts=0)
    assert r.solved and abs(r.samples[-1][2] - g[2]) % (2 * math.pi) < 1e-6
