"""One run, isolated: the forked child's row, and how the worker records a child that crashes or
overruns (real signals, in a fresh process so that nothing of the test process is forked)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import MAPS, ROOT
from nhplan.batch import make_study


def _in_fresh_process(body: str) -> dict:
    code = ("import json, os, signal, time, sys\n"
            "from nhplan.batch import make_study\nfrom nhplan.batch import execute as ex\n"
            f"st = make_study([{str(MAPS / 'perpendicular.yaml')!r}], planners=['nhplan:restarts=0'], time_limit=0.2)\n"
            "run = st.runs()[0]\nsc = st.scenarios[0]\nveh = st.vehicle(run.vehicle, sc)\n"
            "ex.prepare_worker()\nspec, cc = ex._setup(run.digest, sc.path, veh)\n" + body +
            "\nrow = ex.run_forked(run, spec, veh, cc)\nprint(json.dumps({k: v for k, v in row.items() "
            "if isinstance(v, (str, int, float, bool, type(None)))}))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_child_that_segfaults_is_recorded_crashed_with_its_signal():
    row = _in_fresh_process("ex.child_row = lambda *a: os.kill(os.getpid(), signal.SIGSEGV)")
    assert row["nhplan_status"] == "crashed" and "SIGSEGV" in row["message"] and not row["solved"]


def test_a_child_that_overruns_is_killed_and_recorded_timeout():
    row = _in_fresh_process("ex.GRACE_S = 0.3\nex.child_row = lambda *a: time.sleep(60)")
    assert row["nhplan_status"] == "timeout"
    assert 0.5 <= row["time"] < 5.0             # killed at 0.2 x 1.25 + 0.3 s, not after 60 s


def test_a_child_that_raises_is_a_row_not_a_lost_batch():
    row = _in_fresh_process("ex.child_row = lambda *a: 1 / 0")
    assert row["nhplan_status"] == "crashed" and "status 70" in row["message"]


def test_the_row_of_a_solved_run_is_measured_from_its_certified_path():
    import zlib
    from nhplan.batch import execute as ex
    from nhplan.collision import CollisionChecker
    from nhplan.export import path_metrics
    st = make_study([str(MAPS / "perpendicular.yaml")], planners=["nhplan:restarts=0"], time_limit=5,
                    store_paths=True)
    run = st.runs()[0]
    sc = st.scenarios[0]
    veh = st.vehicle(run.vehicle, sc)
    cc = CollisionChecker(sc.spec.world, veh)
    row = ex.child_row(run, sc.spec, veh, cc)        # in this process: the same function the child runs
    assert row["nhplan_status"] == "solved" and row["solved"] and row["correct_solution"]
    doc = json.loads(zlib.decompress(row["path"]))
    S, g, s = np.array(doc["samples"]), np.array(doc["direction"]), np.array(doc["s"])
    m = path_metrics(S, g, s)
    assert row["solution_length"] == pytest.approx(s[-1] - s[0], abs=1e-9) == pytest.approx(m["length"])
    assert row["cusps"] == m["cusps"] == int(np.sum(g[1:-1] != g[:-2]))
    assert np.abs(S[-1] - np.array(run.goal)).max() <= 1e-6 and row["goal_error"] <= 1e-6
    assert np.allclose(S[0], run.start, atol=1e-6)
    assert 0 < row["mean_curvature"] <= row["max_curvature"] + 1e-9 <= 1 / veh.min_turning_radius + 1e-6
    exact = cc.clearance(S)
    assert row["min_clearance"] == pytest.approx(exact.min(), abs=0.02)
    assert exact.min() - 1e-9 <= row["mean_clearance"] <= exact.max() + 1e-9
    assert cc.exact_valid(S).all()
    assert row["time_first_path"] <= row["time_total"] <= row["time"]
    assert row["peak_memory_mb"] > 10 and row["steering_calls"] > 0


def test_a_peer_path_is_certified_the_same_way():
    from nhplan.batch import execute as ex
    from nhplan.collision import CollisionChecker
    st = make_study([str(MAPS / "deadend.yaml")], planners=["ompl:rrtconnect"], time_limit=5, store_paths=True)
    run = st.runs()[0]
    sc = st.scenarios[0]
    veh = st.vehicle(run.vehicle, sc)
    row = ex.child_row(run, sc.spec, veh, CollisionChecker(sc.spec.world, veh))
    assert row["nhplan_status"] in ("solved", "no-path", "timeout")
    if row["solved"]:
        import zlib
        doc = json.loads(zlib.decompress(row["path"]))
        S = np.array(doc["samples"]) if "samples" in doc else None
        assert doc["status"] == "solved" and row["goal_error"] <= 1e-6
        assert S is None or np.allclose(S[-1][:2], run.goal[:2], atol=1e-6)
