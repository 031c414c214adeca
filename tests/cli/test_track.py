"""`nhplan track` and `nhplan stabilize` through click's CliRunner: outputs, exit statuses, errors."""

import json

import pytest
from click.testing import CliRunner

from nhplan.cli import main
from tests.conftest import MAPS

OPEN = """\
nhplan: 1
name: open-street
bounds: [0, 0, 40, 14]
vehicle: car
obstacles:
  - rectangle: {center: [20, 1], size: [40, 2], yaw: 0}
queries:
  - name: lane-change
    start: [4, 5, 0]
    goal: [30, 8, 0]
"""


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def plan_json(tmp_path_factory):
    d = tmp_path_factory.mktemp("track")
    m = d / "open.yaml"
    m.write_text(OPEN)
    r = run("plan", "--map", m, "--json", d / "p.json", "--time", 2, "-q")
    assert r.exit_code == 0, r.output
    return m, d / "p.json", d


def test_track_a_plan_file_with_every_controller(plan_json):
    m, p, d = plan_json
    r = run("track", "--plan", p, "--initial-error", "0,0.3,2", "--json", d / "t.json", "--png", d / "t.png")
    assert r.exit_code == 0, r.output
    for c in ("lqr", "open-loop", "pure-pursuit", "stanley"):
        assert f"{c}: " in r.output
    doc = json.loads((d / "t.json").read_text())
    assert doc["format"] == "nhplan-track/1" and [x["controller"] for x in doc["runs"]][0] == "lqr"
    assert doc["runs"][0]["status"] == "reached" and doc["runs"][0]["position_error"] < 0.1
    assert (d / "t.png").stat().st_size > 10_000


def test_track_plans_for_tracking_from_a_map(plan_json, tmp_path):
    m, p, d = plan_json
    r = run("track", "--map", m, "--controller", "lqr", "--steer-bias", 2, "--noise", "0.02,0.5", "--json", "-")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["runs"][0]["disturbances"]["steer_bias_deg"] == pytest.approx(2.0)
    assert "solved" in r.stderr and "lqr: reached" in r.stderr


def test_monte_carlo_summary(plan_json):
    m, p, d = plan_json
    r = run("track", "--plan", p, "--controller", "lqr", "--controller", "open-loop", "--trials", 8,
            "--sigma", "0.1,2", "--bias-range", 3, "--noise", "0.02,0.5", "--json", d / "mc.json", "--png",
            d / "mc.png", "-q")
    doc = json.loads((d / "mc.json").read_text())
    assert doc["format"] == "nhplan-track-mc/1" and doc["trials"] == 8
    assert set(doc["summary"]) == {"lqr", "open-loop"}
    trials = doc["runs"]["lqr"]
    assert [t["trial"] for t in trials] == list(range(8))
    assert [t["initial_error"] for t in trials] == [t["initial_error"] for t in doc["runs"]["open-loop"]]
    ok = sum(t["status"] == "reached" for t in trials) / 8
    assert ok == pytest.approx(doc["summary"]["lqr"]["success_rate"])
    assert r.exit_code == (0 if doc["summary"]["lqr"]["success_rate"] == 1.0 else 1)
    assert (d / "mc.png").exists()


def test_animation_of_the_runs(plan_json):
    m, p, d = plan_json
    r = run("track", "--plan", p, "--controller", "lqr", "--initial-error", "0,0.3,0", "--animate", d / "a.gif",
            "-q")
    assert r.exit_code == 0, r.output
    from PIL import Image
    with Image.open(d / "a.gif") as im:
        assert im.n_frames > 10


def test_exit_status_follows_the_first_controller(plan_json):
    m, p, d = plan_json
    r = run("track", "--plan", p, "--controller", "open-loop", "--steer-bias", 5, "-q")
    assert r.exit_code == 1


@pytest.mark.parametrize("args, words", [
    (["--controller", "stanley"], "does not apply"),
    (["--initial-error", "1,2"], "--initial-error: expected 3 numbers"),
    (["--noise", "0.1,nan"], "--noise: expected finite numbers"),
    (["--tolerance", "-1,2"], "--tolerance: expected numbers >= 0"),
    (["--trials", 3, "--animate", "x.gif"], "--animate: animations show single runs"),
    (["--query", "park"], "--plan already has its start and goal"),
])
def test_bad_options_get_one_line_and_status_2(plan_json, args, words, tmp_path):
    m, p, d = plan_json
    src = p
    if "stanley" in args:     # a trailer plan: stanley does not apply
        src = tmp_path / "dock.json"
        # in a fresh process: OMPL's generator is seeded once per process, so a plan made here
        # would depend on the tests that ran before it
        import subprocess
        import sys
        out = subprocess.run([sys.executable, "-m", "nhplan", "plan", "--map", str(MAPS / "loading-dock.yaml"),
                              "--json", str(src), "--no-optimize", "--restarts", "0", "-q"],
                             capture_output=True, text=True)
        assert out.returncode == 0, out.stdout + out.stderr
    r = run("track", "--plan", src, *args)
    assert r.exit_code == 2, r.output
    err = [ln for ln in r.stderr.splitlines() if ln.startswith("Error")]
    assert len(err) == 1 and words in err[0] and "Traceback" not in r.output


@pytest.mark.parametrize("content, words", [
    ("{bad", "not valid JSON"),
    ('{"format": "nhplan-path/1", "status": "solved", "state_names": ["x", "y"]}', "another vehicle"),
    ('{"format": "other"}', "not an nhplan path"),
    ('[{"format": "nhplan-path/1"}]', "several plans"),
    ('{"format": "nhplan-path/1", "status": "no-path"}', "not solved"),
    ('{"format": "nhplan-path/1", "status": "solved", "state_names": ["x", "y", "yaw"], "samples": [[0, 0, NaN]]}',
     "not a number"),
    ("[" * 100000, "nested too deeply"),
    ("\xff\xfe", "not a text (UTF-8) file"),
])
def test_bad_plan_files(plan_json, tmp_path, content, words):
    m, p, d = plan_json
    f = tmp_path / "bad.json"
    f.write_bytes(content.encode("latin-1"))
    r = run("track", "--plan", f, "--map", m)
    assert r.exit_code == 2 and words in r.stderr and str(f) in r.stderr, r.output


def test_a_plan_of_another_vehicle(plan_json):
    m, p, d = plan_json
    r = run("track", "--plan", p, "--vehicle", "truck-trailer")
    assert r.exit_code == 2 and "another vehicle" in r.stderr


def test_stabilize_command(tmp_path):
    r = run("stabilize", "--system", "car", "--from", "1,0.5,20", "--png", tmp_path / "s.png", "--json",
            tmp_path / "s.json")
    assert r.exit_code == 0, r.output
    assert "Brockett: fails" in r.output and "reached 0.001" in r.output
    doc = json.loads((tmp_path / "s.json").read_text())
    assert doc["reached"] and doc["law"] == "homogeneous"
    r = run("stabilize", "--system", "car-steer", "--from", "0.8,-0.5,15,5", "--json", "-", "-q")
    assert r.exit_code == 0 and json.loads(r.stdout)["law"] == "sampled"


@pytest.mark.parametrize("args, words", [
    (["--system", "chained:3", "--from", "1,2"], "--from: expected 3 numbers"),
    (["--system", "chained:4", "--from", "1,2,3,4", "--law", "homogeneous"], "--law: the homogeneous law"),
    (["--system", "boat", "--from", "1,2,3"], "--system: unknown system"),
    (["--system", "car", "--from", "0,0,100"], "--from: the start is outside"),
])
def test_stabilize_bad_input(args, words):
    r = run("stabilize", *args)
    assert r.exit_code == 2 and words in r.stderr, r.output
