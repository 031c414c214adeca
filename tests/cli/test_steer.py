"""`nhplan steer --model ...` through click's CliRunner."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from nhplan.cli import main
from nhplan.steering import ReedsShepp


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_steer_prints_word_and_length():
    r = run("steer", "--from", "0,0,0", "--to", "0,2,0", "--radius", "4")
    assert r.exit_code == 0, r.output
    p = ReedsShepp(4.0).path([0, 0, 0], [0, 2, 0])
    assert f"word     {p.word}" in r.output
    assert f"length   {p.length:.4f} m" in r.output


def test_steer_degrees_on_the_command_line():
    r = run("steer", "--from", "0,0,90", "--to", "0,5,90", "--radius", "1", "--json", "-")
    d = json.loads(r.output)
    assert d["format"] == "nhplan-path/1" and d["angle_unit"] == "rad"
    assert d["segments"][0]["word"] == "S+"
    assert d["samples"][0][2] == pytest.approx(math.pi / 2)
    assert d["metrics"]["length"] == pytest.approx(5.0)
    S = np.array(d["samples"])
    assert np.hypot(*np.diff(S[:, :2], axis=0).T).max() <= 0.05 + 1e-12


def test_steer_dubins_note_and_figure(tmp_path):
    png = tmp_path / "d.png"
    r = run("steer", "--model", "dubins", "--from", "0,0,0", "--to", "0,2,0", "--png", png)
    assert r.exit_code == 0
    assert "not locally controllable" in r.output
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_steer_json_file(tmp_path):
    out = tmp_path / "p.json"
    r = run("steer", "--from", "0,0,0", "--to", "-6,1,30", "--json", out)
    assert r.exit_code == 0
    d = json.loads(out.read_text())
    assert d["direction"][0] == -1 and d["metrics"]["cusps"] >= 0
    assert d["samples"][-1][:2] == [-6.0, 1.0]


@pytest.mark.parametrize("args,words", [
    (["--from", "0,0", "--to", "1,1,0"], "--from: expected 3 numbers, got 2"),
    (["--from", "0,a,0", "--to", "1,1,0"], "--from: expected numbers"),
    (["--from", "0,0,0", "--to", "1,1,nan"], "--to: expected finite numbers"),
    (["--from", "0,0,0", "--to", "1,1,0", "--radius", "-1"], "--radius: must be >= 0.01"),
    (["--from", "0,0,0", "--to", "1,1,0", "--vehicle", "bus"], "unknown vehicle preset"),
])
def test_steer_bad_input(args, words):
    r = run("steer", *args)
    assert r.exit_code == 2
    assert words in r.output and "Traceback" not in r.output


def test_steer_system_sinusoid_json():
    r = CliRunner().invoke(main, ["steer", "--system", "car-steer", "--from", "0,0,0,0", "--to", "0,2,0,0",
                                  "--json", "-"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["format"] == "nhplan-path/1" and d["state_names"] == ["x", "y", "yaw", "steer"]
    assert d["goal_error"] < 1e-8 and len(d["t"]) == len(d["inputs"]) == len(d["samples"])
    assert d["samples"][-1][1] == pytest.approx(2.0, abs=1e-8)


def test_steer_system_text_and_errors():
    r = run("steer", "--system", "chained:5", "--method", "sinusoid-onestep", "--from", "0,0,0,0,0",
            "--to", "1,0,0,0,1")
    assert r.exit_code == 0 and "final error" in r.output and "stage 1" in r.output
    r = run("steer", "--system", "car-steer", "--from", "0,0,0", "--to", "0,2,0,0")
    assert r.exit_code == 2 and "--from: expected 4 numbers" in r.output
    r = run("steer", "--system", "car-steer", "--from", "0,0,0,0", "--to", "0,2,95,0")
    assert r.exit_code == 2 and "domain" in r.output
    r = run("steer", "--system", "unicycle", "--from", "0,0,0", "--to", "0,0,10")
    assert r.exit_code == 2 and "not available" in r.output


def test_steer_system_trailers_steer_and_canonical():
    r = CliRunner().invoke(main, ["steer", "--system", "trailers-steer:1", "--from", "0,0,0,0,0",
                                  "--to", "3,1,0,10,5", "--json", "-"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["state_names"] == ["x", "y", "steer", "yaw", "trailer1_yaw"] and d["goal_error"] < 1e-8
    assert d["samples"][-1][3] == pytest.approx(math.radians(10), abs=1e-8)
    r = run("steer", "--system", "chained-canonical:2,2", "--from", "0,0,0,0,0", "--to", "1,1,0,0.5,-0.5")
    assert r.exit_code == 0 and "final error" in r.output
    r = run("steer", "--system", "chained-canonical:2", "--from", "0,0,0,0,0", "--to", "1,1,0,0.5,-0.5")
    assert r.exit_code == 2 and "m,k" in r.output


def test_the_curve_check_can_fail():
    # the check behind `steer`'s "solved": a curve whose segments do not reach the goal is refused
    import dataclasses
    import numpy as np
    from nhplan.cli.steer import check_curve
    from nhplan.steering import make_steering
    q0, q1 = np.array([0.0, 0.0, 0.0]), np.array([3.0, 2.0, 0.5])
    p = make_steering("reeds-shepp", 4.0).path(q0, q1)
    S, g, s = p.sample(0.05)
    assert check_curve(p, q0, q1, S, s, 0.05) is None
    bent = dataclasses.replace(p, lengths=np.asarray(p.lengths) * 1.01)
    assert "from the goal" in check_curve(bent, q0, q1, *bent.sample(0.05)[::2], 0.05)
    assert "apart" in check_curve(p, q0, q1, S[::3], s[::3], 0.05)
    assert "not finite" in check_curve(p, q0, q1, S * np.nan, s, 0.05)
