"""The OMPL layer: every planner name works, yaw at +-pi is accepted, bad names are refused."""

import math

import numpy as np
import pytest

from nhplan.errors import NhplanError
from nhplan.planning import _ompl


def free(x, y, th):
    return (x - 10) ** 2 + (y - 5) ** 2 > 4.0


@pytest.mark.parametrize("planner", ["rrtconnect", "rrt", "rrtstar", "informedrrtstar", "bitstar", "prmstar",
                                     "kpiece", "prm", "fmt", "sorrtstar"])
def test_planners_solve_in_se2(planner):
    out = _ompl.solve("se2", (0, 0, 20, 10), [2, 5, 0], [18, 5, math.pi], free, planner=planner,
                      time_limit=3.0, iterations=300)
    assert out.status == "solved", out.message
    S = out.states
    assert np.allclose(S[0, :2], [2, 5]) and np.allclose(S[-1, :2], [18, 5])
    assert all(free(*s) for s in S)


def test_yaw_of_exactly_pi_is_a_valid_start():
    out = _ompl.solve("se2", (0, 0, 20, 10), [2, 5, math.pi], [18, 5, -math.pi], free, time_limit=2.0)
    assert out.status == "solved"


def test_motion_check_is_used():
    calls = []

    def mc(a, b):
        calls.append(1)
        return True
    out = _ompl.solve("se2", (0, 0, 20, 10), [2, 2, 0], [18, 8, 0], lambda x, y, t: True, motion_check=mc)
    assert out.status == "solved" and calls


@pytest.mark.parametrize("name,space,needle", [("nope", "se2", "unknown planner"),
                                               ("aorrtc", "dubins", "not safe"),
                                               ("prmstar", "dubins", "not safe")])
def test_bad_planner_names(name, space, needle):
    with pytest.raises(NhplanError, match=needle):
        _ompl.check_planner(name, space)


def test_planner_aliases():
    assert _ompl.check_planner("RRT*") == "rrtstar" and _ompl.check_planner("RRT-Connect") == "rrtconnect"


def test_cli_offers_exactly_the_planners():
    from nhplan.cli.plan import plan
    (opt,) = [p for p in plan.params if p.name == "planner"]
    assert set(opt.type.choices) == set(_ompl.PLANNERS) | {"auto"}
