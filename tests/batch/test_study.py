"""Studies: planner configurations, scenario expansion, query selection, batch files, checks
before anything runs."""

from __future__ import annotations

import os

import pytest
from hypothesis import given, settings, strategies as hst

from conftest import DATA, MAPS
from nhplan.batch import StudyError, load_study, make_study, parse_planner
from nhplan.batch.study import select_queries
from nhplan.errors import NhplanError


def test_planner_configurations_parse_and_label():
    pc = parse_planner("nhplan:restarts=0,planner=bitstar,optimize=false")
    assert pc.kind == "nhplan" and pc.kwargs == {"restarts": 0, "planner": "bitstar", "optimize": False}
    assert pc.label == "nhplan:optimize=false,planner=bitstar,restarts=0"      # sorted: one label per config
    assert parse_planner(pc.label) == pc
    o = parse_planner("ompl:RRTstar")
    assert o.kind == "ompl" and o.planner == "rrtstar" and o.anytime and o.label == "ompl:rrtstar"
    assert not parse_planner("ompl:rrtconnect").anytime
    assert parse_planner("nhplan").label == "nhplan"


@pytest.mark.parametrize("text, says", [
    ("nhplan:restarts=two", "expected int"),
    ("nhplan:bogus=1", "unknown option 'bogus'"),
    ("nhplan:restarts", "expected OPTION=VALUE"),
    ("nhplan:planner=nosuch", "unknown planner"),
    ("ompl:nosuch", "unknown OMPL planner"),
    ("rrt", "unknown planner configuration"),
    ("nhplan:cusp_cost=nan", "expected float"),
    ("", "expected a planner configuration"),
    ("nhplan:optimize=maybe", "expected bool"),
])
def test_bad_planner_configurations_are_refused_by_name(text, says):
    with pytest.raises(StudyError) as e:
        parse_planner(text)
    assert says in str(e.value) and "\n" not in str(e.value)


@given(hst.text(max_size=40))
@settings(max_examples=200, deadline=None)
def test_any_text_is_a_configuration_or_one_clear_error(text):
    try:
        pc = parse_planner(text)
    except NhplanError as e:
        assert "\n" not in e.line()
    else:
        assert parse_planner(pc.label) == pc


def test_runs_expand_every_combination_with_stable_keys():
    st = make_study([str(MAPS / "perpendicular.yaml"), str(MAPS / "deadend.yaml")],
                    planners=["nhplan", "ompl:rrtconnect"], seeds=[0, 3], time_limit=2)
    runs = st.runs()
    nq = sum(len(s.queries) for s in st.scenarios)
    assert len(runs) == nq * 2 * 2
    assert len({r.key for r in runs}) == len(runs)
    again = make_study([str(MAPS / "perpendicular.yaml"), str(MAPS / "deadend.yaml")],
                       planners=["nhplan", "ompl:rrtconnect"], seeds=[0, 3], time_limit=2)
    assert [r.key for r in again.runs()] == [r.key for r in runs]
    assert {r.seed for r in runs} == {0, 3}


def test_content_hash_follows_the_content_not_the_name(tmp_path):
    a = tmp_path / "a.yaml"
    a.write_text((MAPS / "perpendicular.yaml").read_text())
    b = tmp_path / "b.yaml"
    b.write_text((MAPS / "perpendicular.yaml").read_text().replace("bounds: [0, 0, 30, 17]", "bounds: [0, 0, 31, 17]"))
    da = make_study([str(a)]).scenarios[0].digest
    assert make_study([str(a)]).scenarios[0].digest == da
    assert make_study([str(b)]).scenarios[0].digest != da


def test_directories_and_globs_expand_to_their_map_files(tmp_path):
    st = make_study([str(MAPS)], vehicles=["car"], limit=1)
    names = {s.name for s in st.scenarios}
    assert {"parking.yaml", "deadend.yaml", "slalom.yaml"} <= names
    g = make_study([str(DATA / "tpcap" / "Case1*.csv")])
    assert [s.name for s in g.scenarios] == ["Case1.csv", "Case10.csv"]


def test_peers_are_skipped_for_vehicles_they_cannot_plan():
    st = make_study([str(MAPS / "loading-dock.yaml")], planners=["nhplan", "ompl:rrtconnect"])
    assert {r.planner.label for r in st.runs()} == {"nhplan"}
    assert st.skipped and "truck-trailer" in st.skipped[0][0]
    with pytest.raises(StudyError, match="nothing to run"):
        make_study([str(MAPS / "loading-dock.yaml")], planners=["ompl:rrtconnect"])


def test_query_selection_is_fixed_and_in_file_order():
    qs = list(range(100))
    a = select_queries(qs, None, 10, 0)
    assert a == select_queries(qs, None, 10, 0) and a == sorted(a) and len(set(a)) == 10
    assert select_queries(qs, 5, None) == [0, 1, 2, 3, 4]
    assert select_queries(qs, None, 500) == qs


def test_movingai_scenarios_sampled():
    st = make_study([str(DATA / "movingai" / "Berlin_0_256.map")], sample=20, vehicles=["car"])
    assert len(st.scenarios[0].queries) == 20
    st2 = make_study([str(DATA / "movingai" / "Berlin_0_256.map")], scen=str(DATA / "movingai" / "Berlin_0_256.map.scen"),
                     limit=3, vehicles=["car"])
    assert [q.name for q in st2.scenarios[0].queries] == ["scen0", "scen1", "scen2"]


@pytest.mark.parametrize("kwargs, says", [
    (dict(scenarios=["nosuch.yaml"]), "no such file"),
    (dict(scenarios=[]), "at least one scenario"),
    (dict(scenarios=["__MAPS__/*.nothing"]), "no file matches"),
    (dict(scenarios=["__MAPS__/parking.yaml"], seeds=[1, 1]), "distinct seeds"),
    (dict(scenarios=["__MAPS__/parking.yaml"], vehicles=["bus"]), "unknown vehicle preset"),
    (dict(scenarios=["__MAPS__/parking.yaml"], time_limit=0), "time limit"),
    (dict(scenarios=["__MAPS__/parking.yaml"], planners=["nhplan:restarts=-1"]), "restarts"),
    (dict(scenarios=["__MAPS__/parking.yaml"], planners=["nhplan", "nhplan"]), "twice"),
    (dict(scenarios=["__MAPS__/parking.yaml"], scen="x.scen"), "MovingAI"),
    (dict(scenarios=["__MAPS__/parking.yaml"], vehicles=["dubins"], planners=["ompl:rrtstar"]), "not safe"),
])
def test_bad_studies_are_refused_before_anything_runs(kwargs, says):
    kw = dict(kwargs)
    scen = [s.replace("__MAPS__", str(MAPS)) for s in kw.pop("scenarios")]
    with pytest.raises(NhplanError) as e:
        make_study(scen, **kw)
    assert says in e.value.line() and "\n" not in e.value.line()


def test_an_unreadable_scenario_names_the_file(tmp_path):
    bad = tmp_path / "broken.yaml"
    bad.write_text("nhplan: 1\nbounds: [0, 0, 10]\n")
    with pytest.raises(NhplanError) as e:
        make_study([str(MAPS / "parking.yaml"), str(bad)])
    assert str(bad) in e.value.line()


def test_batch_file(tmp_path):
    (tmp_path / "maps").mkdir()
    for f in ("perpendicular.yaml", "deadend.yaml"):
        (tmp_path / "maps" / f).write_text((MAPS / f).read_text())
    p = tmp_path / "study.yaml"
    p.write_text("nhplan-batch: 1\nname: two maps\nscenarios:\n  - maps: [maps/perpendicular.yaml]\n"
                 "  - {maps: maps/deadend.yaml, limit: 1}\nvehicles: [car]\n"
                 "planners: [nhplan, 'ompl:rrtconnect']\nseeds: 2\ntime: 3\n")
    st = load_study(str(p))
    assert st.name == "two maps" and st.seeds == [0, 1] and st.time_limit == 3.0
    assert [len(s.queries) for s in st.scenarios] == [2, 1]
    assert len(st.runs()) == 3 * 2 * 2
    over = load_study(str(p), seeds=[5], planners=["nhplan"])
    assert {r.seed for r in over.runs()} == {5} and {r.planner.label for r in over.runs()} == {"nhplan"}


@pytest.mark.parametrize("text, says", [
    ("nhplan-batch: 1\nscenarios: [maps/a.yaml]\nplaners: [nhplan]\n", "unknown key 'planers'"),
    ("nhplan-batch: 2\nscenarios: [maps/a.yaml]\n", "unsupported version"),
    ("nhplan-batch: 1\n", "missing required key 'scenarios'"),
    ("nhplan-batch: 1\nscenarios: [{maps: a.yaml, sample: 0}]\n", "sample"),
    ("nhplan-batch: 1\nscenarios: [a.yaml]\nseeds: [a]\n", "seeds"),
    ("nhplan-batch: 1\nscenarios: [a.yaml]\ntime: '!!python/object:os.system'\n", "time"),
    ("nhplan-batch: 1\nscenarios: [nosuch.yaml]\n", "no such file"),
])
def test_bad_batch_files_name_file_and_entry(tmp_path, text, says):
    p = tmp_path / "study.yaml"
    p.write_text(text)
    with pytest.raises(NhplanError) as e:
        load_study(str(p))
    line = e.value.line()
    assert says in line and "\n" not in line
    assert "study.yaml" in line or "nosuch" in line
