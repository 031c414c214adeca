"""`nhplan check` through click's CliRunner."""

import json

import pytest
from click.testing import CliRunner

from nhplan.cli import main
from conftest import MAPS, DATA

GOOD = """
nhplan: 1
bounds: [0, 0, 30, 12]
obstacles:
  - rectangle: {center: [15, 6], size: [2, 2]}
queries:
  - {name: a, start: [4, 3, 0], goal: [24, 9, 180]}
"""


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_version_and_help():
    assert run("--version").output.startswith("nhplan, version")
    out = run("check", "--help").output
    assert "Examples" in out and "--vehicle" in out


def test_check_ok_summary(tmp_path):
    png = tmp_path / "m.png"
    svg = tmp_path / "m.svg"
    r = run("check", MAPS / "parking.yaml", "--png", png, "--svg", svg)
    assert r.exit_code == 0, r.output
    assert "queries  2" in r.output and "park" in r.output and "clearance" in r.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in svg.read_bytes()[:400]


def test_check_json(write_map):
    r = run("check", write_map(GOOD), "--json")
    assert r.exit_code == 0
    d = json.loads(r.output)
    assert d["ok"] and d["obstacles"]["polygons"] == 1
    assert d["queries"][0]["goal"][2] == pytest.approx(180)
    assert d["queries"][0]["start_clearance"] == pytest.approx(3 - 0.9)   # half width 0.9 from y = 3 to the bottom edge
    assert d["vehicle"]["state_names"] == ["x", "y", "yaw"]


def test_quiet(write_map):
    r = run("-q", "check", write_map(GOOD))
    assert r.exit_code == 0 and r.output == ""


@pytest.mark.parametrize("edit,words", [
    (("[4, 3, 0]", "[15, 6, 0]"), "queries[a].start: the car overlaps obstacle polygon 0 by"),
    (("[24, 9, 180]", "[29, 9, 0]"), "queries[a].goal: the car leaves the bounds by 2.60 m"),
    (("[4, 3, 0]", "[4, 3, 0, 5]"), "queries[a].start: expected 3 numbers (x, y, yaw), got 4"),
])
def test_bad_query_exit_2(write_map, edit, words):
    path = write_map(GOOD.replace(*edit))
    r = CliRunner().invoke(main, ["check", path])
    assert r.exit_code == 2
    assert "Traceback" not in r.output
    assert f"Error: {path}: {words}" in r.output


@pytest.mark.parametrize("args,words", [
    (["check", "nope.yaml"], "nope.yaml: no such file"),
    (["check", str(DATA / "ros" / "empty_room.yaml")], "image: image file"),
    (["check", str(MAPS / "parking.yaml"), "--vehicle", "bus"], "unknown vehicle preset 'bus'"),
    (["check", str(MAPS / "parking.yaml"), "--png", "x.jpg"], "must end in .png or .svg"),
])
def test_errors_one_line(args, words, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.startswith("Error:")]
    assert len(lines) == 1 and words in lines[0]
    assert "Traceback" not in r.output


def test_verbose_shows_traceback():
    r = CliRunner().invoke(main, ["-v", "check", "nope.yaml"])
    assert r.exit_code == 2
    assert "Traceback" in r.output


def test_vehicle_with_trailer_check(tmp_path):
    r = run("check", MAPS / "warehouse.yaml", "--vehicle", "truck-trailer", "--png", tmp_path / "w.png")
    assert r.exit_code == 0
    # trailers are completed aligned behind the truck and shown with their angles
    assert "(12.00, 6.00, 0.0°, 0.0°) clearance 1.20 m" in r.output
    # a jack-knifed trailer is refused, and says so
    r = CliRunner().invoke(main, ["check", str(_jackknifed(tmp_path)), "--vehicle", "truck-trailer"])
    assert r.exit_code == 2 and "jack-knifed" in r.output


def _jackknifed(tmp_path):
    p = tmp_path / "jk.yaml"
    p.write_text(GOOD.replace("[4, 3, 0]", "[8, 4, 0, 95]").replace("[30, 12]", "[30, 20]"))
    return p
