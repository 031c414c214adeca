"""`nhplan analyze` through click's CliRunner."""

import json
import math

import pytest
from click.testing import CliRunner

from nhplan.cli import main


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_text_output_explains():
    r = run("analyze", "--system", "car-steer")
    assert r.exit_code == 0, r.output
    assert "growth      (2, 3, 4)" in r.output
    assert "degree      2" in r.output and "some texts count 3" in r.output
    assert "Brockett    fails" in r.output and "no continuous static feedback" in r.output


def test_json_keys():
    r = run("analyze", "--system", "trailers:2", "--json")
    d = json.loads(r.output)
    for k in ("system", "n", "m", "growth_vector", "degree_of_nonholonomy", "controllable", "regular", "brockett"):
        assert k in d
    assert d["n"] == 5 and d["m"] == 2 and d["growth_vector"] == [2, 3, 4, 5]
    assert d["brockett"]["verdict"] == "fails" and d["brockett"]["reason"]


def test_at_takes_degrees():
    r = run("analyze", "--system", "trailers:2", "--at", "0,0,0,90,180", "--depth", "5", "--json")
    d = json.loads(r.output)
    assert d["point"][3] == pytest.approx(math.pi / 2) and d["regular"] is False


def test_hall_json():
    r = run("analyze", "--hall", "2", "5", "--json")
    d = json.loads(r.output)
    assert d["sizes"] == [2, 1, 2, 3, 6] and d["basis"][12] == "[[X,Y],[X,[X,Y]]]"


@pytest.mark.parametrize("args,needle", [
    (["--system", "boat"], "unknown system"),
    (["--system", "car", "--at", "1,2"], "--at: expected 3 numbers"),
    (["--system", "car", "--depth", "0"], "--depth"),
    ([], "--system"),
    (["--hall", "0", "3"], "--hall"),
])
def test_bad_input(args, needle):
    r = run("analyze", *args)
    assert r.exit_code == 2 and needle in r.output and "Traceback" not in r.output


def test_plan_json_carries_the_analysis(tmp_path):
    from tests.conftest import MAPS
    out = tmp_path / "p.json"
    r = run("-q", "plan", "--map", MAPS / "perpendicular.yaml", "--query", "drive-out", "--json", out)
    assert r.exit_code == 0
    a = json.loads(out.read_text())["analysis"]
    assert a["system"] == "car" and a["growth_vector"] == [2, 3] and a["brockett"]["verdict"] == "fails"


def test_symbolic_flag():
    r = run("analyze", "--system", "car-steer", "--symbolic")
    assert r.exit_code == 0 and "symbolic    (2, 3, 4)" in r.output
