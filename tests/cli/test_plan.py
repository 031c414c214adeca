"""`nhplan plan` through click's CliRunner: outputs, exit statuses, errors."""

import csv
import json

import numpy as np
import pytest
from click.testing import CliRunner

from nhplan.cli import main
from tests.conftest import MAPS

PARK = str(MAPS / "parking.yaml")


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def park_outputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("plan")
    r = run("plan", "--map", PARK, "--query", "park", "--json", d / "p.json", "--csv", d / "p.csv",
            "--png", d / "p.png", "--svg", d / "p.svg")
    return r, d


def test_plan_writes_json_csv_and_figures(park_outputs):
    r, d = park_outputs
    assert r.exit_code == 0, r.output
    assert "parallel-parking / park: solved" in r.output and "cusp" in r.output
    doc = json.loads((d / "p.json").read_text())
    for k in ("format", "status", "angle_unit", "state_names", "samples", "direction", "s", "segments", "metrics"):
        assert k in doc
    assert doc["format"] == "nhplan-path/1" and doc["status"] == "solved" and doc["state_names"] == ["x", "y", "yaw"]
    assert set(doc["metrics"]) >= {"length", "cusps", "max_curvature", "min_clearance", "aol", "time_s"}
    assert set(doc["metrics"]["time_s"]) >= {"global", "approximate", "optimize", "total"}
    assert all(seg["steer"] == "reeds-shepp" and seg["word"] for seg in doc["segments"])
    assert len(doc["samples"]) == len(doc["direction"]) == len(doc["s"])
    rows = list(csv.reader((d / "p.csv").open()))
    assert rows[0] == ["x", "y", "yaw", "gear", "s"] and len(rows) == len(doc["samples"]) + 1
    assert np.allclose([float(v) for v in rows[-1][:3]], doc["samples"][-1], atol=1e-6)
    assert (d / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (d / "p.svg").read_bytes()[:400]


def test_plan_json_on_stdout_is_clean():
    r = CliRunner(mix_stderr=False).invoke(main, ["plan", "--map", PARK, "--query", "leave", "--json", "-"]) \
        if "mix_stderr" in CliRunner.__init__.__code__.co_varnames else None
    if r is None:                       # click >= 8.2 keeps stderr apart by default
        r = CliRunner().invoke(main, ["plan", "--map", PARK, "--query", "leave", "--json", "-"])
    assert r.exit_code == 0
    doc = json.loads(r.stdout)
    assert doc["status"] == "solved" and doc["query"] == "leave"


def test_every_query_by_default_and_file_names(tmp_path):
    r = run("-q", "plan", "--map", MAPS / "perpendicular.yaml", "--json", tmp_path / "o.json")
    assert r.exit_code == 0 and r.output == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o-back-in.json", "o-drive-out.json"]


def test_start_goal_on_the_command_line_in_degrees():
    r = CliRunner().invoke(main, ["plan", "--map", PARK, "--start", "3,6,0", "--goal", "28,6.5,180", "--json", "-"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["samples"][-1][2] == pytest.approx(np.pi, abs=1e-6) or doc["samples"][-1][2] == pytest.approx(
        -np.pi, abs=1e-6)


def test_no_path_exits_1_and_still_writes_json(write_map, tmp_path):
    m = write_map("""
        nhplan: 1
        bounds: [0, 0, 30, 12]
        obstacles:
          - rectangle: {center: [15, 6], size: [1, 12], yaw: 0}
        queries:
          - {name: across, start: [4, 6, 0], goal: [26, 6, 0]}
        """)
    out = tmp_path / "no.json"
    r = run("plan", "--map", m, "--time", "0.3", "--json", out)
    assert r.exit_code == 1, r.output
    doc = json.loads(out.read_text())
    assert doc["status"] in ("no-path", "timeout") and doc["samples"] == [] and doc["message"]


@pytest.mark.parametrize("args,needle", [
    (["--query", "nope"], "no query named"),
    (["--start", "3,6,0"], "--goal"),
    (["--start", "3,6", "--goal", "28,6,0"], "--start"),
    (["--start", "4,2.1,0", "--goal", "28,6.5,0"], "--start: the car overlaps"),
    (["--vehicle", "truck-trailer"], "trailer 1 leaves the bounds"),
    (["--animate", "x.png"], "--animate"),
    (["--time", "0"], "--time"),
    (["--resolution", "-1"], "--resolution"),
    (["--png", "x.jpg", "--query", "leave"], ".png or .svg"),
])
def test_bad_input_is_one_line_and_exit_2(args, needle):
    r = run("plan", "--map", PARK, *args)
    assert r.exit_code == 2, r.output
    lines = [l for l in r.output.splitlines() if l.startswith("Error")]
    assert len(lines) == 1 and needle in lines[0], r.output
    assert "Traceback" not in r.output


def test_query_in_collision_names_the_file_and_entry(write_map):
    m = write_map("""
        nhplan: 1
        bounds: [0, 0, 30, 12]
        obstacles:
          - circle: {center: [10, 6], radius: 1}
        queries:
          - {name: bad, start: [10, 6, 0], goal: [26, 6, 0]}
        """)
    r = run("plan", "--map", m)
    assert r.exit_code == 2
    assert "m.yaml: queries[bad].start: the car overlaps circle 0" in r.output


def test_help_teaches():
    r = run("plan", "--help")
    assert r.exit_code == 0
    for word in ("subdivision", "Dubins", "not locally controllable", "Exit status", "Examples"):
        assert word in r.output


def test_plan_trailers_json_lists_the_trailer_and_steering_angles(tmp_path):
    out = tmp_path / "p.json"
    gif = tmp_path / "p.gif"
    r = run("plan", "--map", str(MAPS / "l-corridor.yaml"), "--time", "15", "--restarts", "0",
            "--json", str(out), "--csv", str(tmp_path / "p.csv"), "--animate", str(gif))
    assert r.exit_code == 0, r.output
    d = json.loads(out.read_text())
    assert d["state_names"] == ["x", "y", "yaw", "trailer1_yaw", "trailer2_yaw", "steer"]
    assert len(d["samples"][0]) == 6 and len(d["t"]) == len(d["samples"]) == len(d["inputs"])
    assert d["stats"]["certificate"]["end_error"] < 1e-6
    assert (tmp_path / "p.csv").read_text().splitlines()[0] == "x,y,yaw,trailer1_yaw,trailer2_yaw,steer,gear,s"
    assert gif.read_bytes()[:3] == b"GIF"
