"""How every command ends: internal errors are one line and exit 3 (the JSON says `error`),
-q/-v work after the command, outputs are checked before any work."""

from __future__ import annotations

import json

from click.testing import CliRunner

from conftest import MAPS
from nhplan.cli import main

PARK = str(MAPS / "parking.yaml")


def _run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_internal_error_in_planning_is_one_line_exit_3_and_json_error(monkeypatch, tmp_path):
    import nhplan.planning.pipeline as pipeline

    def broken(*a, **k):
        raise RuntimeError("a bug in the planner")
    monkeypatch.setattr(pipeline, "_plan", broken)
    out = tmp_path / "p.json"
    r = _run("plan", "--map", PARK, "--query", "park", "--json", out)
    assert r.exit_code == 3
    errs = [ln for ln in r.output.splitlines() if ln.startswith("Error:")]
    assert len(errs) == 1 and "internal error: RuntimeError: a bug in the planner" in errs[0]
    assert "Traceback" not in r.output
    doc = json.loads(out.read_text())
    assert doc["status"] == "error" and "a bug in the planner" in doc["message"]
    # -v (after the command) shows the traceback
    r = _run("plan", "--map", PARK, "--query", "park", "-v")
    assert r.exit_code == 3 and "Traceback" in r.output


def test_plan_library_reports_an_internal_error_as_a_status(monkeypatch):
    import nhplan.planning.pipeline as pipeline
    from nhplan.result import PlanStatus
    from nhplan.world import load_map
    monkeypatch.setattr(pipeline, "_plan", lambda *a, **k: [][1])
    spec = load_map(PARK)
    q = spec.query("park")
    r = pipeline.plan(spec.world, spec.default_vehicle(), q.start, q.goal)
    assert r.status is PlanStatus.ERROR and "IndexError" in r.message and "Traceback" in r.stats["traceback"]


def test_internal_error_in_steering_writes_the_json_and_exits_3(monkeypatch, tmp_path):
    import nhplan.steering as steering
    monkeypatch.setattr(steering, "make_steering", lambda *a: (_ for _ in ()).throw(ZeroDivisionError("oops")))
    out = tmp_path / "s.json"
    r = _run("steer", "--from", "0,0,0", "--to", "1,1,0", "--json", out)
    assert r.exit_code == 3 and "internal error: ZeroDivisionError: oops" in r.output
    assert json.loads(out.read_text())["status"] == "error"


def test_internal_error_in_analysis_exits_3(monkeypatch):
    import nhplan.analysis as analysis
    monkeypatch.setattr(analysis, "analyze", lambda *a, **k: 1 / 0)
    r = _run("analyze", "--system", "car")
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert r.exit_code == 3 and len(lines) == 1 and lines[0].startswith("Error: internal error: ZeroDivisionError")


def test_quiet_and_verbose_after_the_command():
    r = _run("plan", "--map", PARK, "--query", "park", "--time", "3", "-q")
    assert r.exit_code == 0 and r.output == ""
    r = _run("check", PARK, "--quiet")
    assert r.exit_code == 0 and r.output == ""
    r = _run("check", "nope.yaml", "-v")
    assert r.exit_code == 2 and "Traceback" in r.output


def test_outputs_are_checked_before_planning(tmp_path, monkeypatch):
    import nhplan.planning.pipeline as pipeline
    called = []
    monkeypatch.setattr(pipeline, "_plan", lambda *a, **k: called.append(1))
    for extra in (["--json", "/proc/nhplan-x.json"], ["--png", tmp_path], ["--json", tmp_path / "a.txt", "--csv",
                                                                           tmp_path / "a.txt"]):
        r = _run("plan", "--map", PARK, "--query", "park", *extra)
        assert r.exit_code == 2 and r.output.count("Error:") == 1, r.output
    assert not called and not list(tmp_path.iterdir())


def test_start_equal_to_goal_is_solved_with_a_zero_length_path(tmp_path):
    out = tmp_path / "z.json"
    r = _run("plan", "--map", PARK, "--start", "4,6,0", "--goal", "4,6,360", "--json", out)
    assert r.exit_code == 0, r.output
    doc = json.loads(out.read_text())
    assert doc["status"] == "solved" and doc["metrics"]["length"] == 0 and len(doc["samples"]) == 1
