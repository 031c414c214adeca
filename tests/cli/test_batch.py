"""`nhplan batch` and `nhplan batch report`: a study from the command line and from a batch file,
its report, and bad input (one line, exit 2, nothing run)."""

from __future__ import annotations

import csv
import sqlite3

import pytest
from click.testing import CliRunner

from nhplan.cli import main
from tests.conftest import DATA, MAPS

QUICK = "nhplan:optimize=false,restarts=0"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def study_db(tmp_path_factory):
    d = tmp_path_factory.mktemp("batch")
    db = d / "s.db"
    r = run("batch", MAPS / "perpendicular.yaml", MAPS / "deadend.yaml", "--planner", QUICK, "--planner",
            "ompl:rrtconnect", "--seed-list", "0,4", "--workers", "2", "--db", db, "--store-paths")
    return r, db, d


def test_batch_runs_a_study_and_prints_its_summary(study_db):
    r, db, _ = study_db
    assert r.exit_code == 0, r.output
    assert "16 runs recorded" in r.output and "| planner |" in r.output and "ompl:rrtconnect" in r.output
    c = sqlite3.connect(db)
    assert c.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == 16
    assert {s for (s,) in c.execute("SELECT DISTINCT seed FROM runs")} == {0, 4}
    assert c.execute("SELECT COUNT(*) FROM runs WHERE solved = 1 AND path IS NULL").fetchone()[0] == 0


def test_batch_report_writes_every_format(study_db):
    _, db, d = study_db
    r = run("batch", "report", db, "--csv", d / "r.csv", "--md", d / "r.md", "--png", d / "r.png",
            "--svg", d / "r.svg", "--html", d / "r.html")
    assert r.exit_code == 0, r.output
    md = (d / "r.md").read_text()
    assert md.startswith("| planner | scenarios | runs | solved |") and md.count("\n") == 2 + 4
    rows = list(csv.DictReader((d / "r.csv").open()))
    assert len(rows) == 16 and {"time_first_path", "solution_length", "nhplan_status"} <= set(rows[0])
    assert (d / "r.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (d / "r.svg").read_bytes()[:500]
    html = (d / "r.html").read_text()
    assert "<table>" in html and "<svg" in html and "perpendicular.yaml" in html


def test_the_length_ratio_is_to_the_best_certified_path_of_the_query(study_db):
    from nhplan.batch import ResultsDB
    from nhplan.batch.report import length_ratios, summarize
    with ResultsDB(study_db[1], lock=False) as db:
        rows = db.rows()
    q = length_ratios(rows)
    solved = [x for r, x in zip(rows, q) if r["solved"]]
    assert min(solved) == 1.0 and all(x >= 1.0 for x in solved)
    per_query = {}
    for r, x in zip(rows, q):
        if r["solved"]:
            per_query.setdefault(r["query"], []).append(x)
    assert all(min(v) == 1.0 for v in per_query.values())
    s = summarize(rows)
    assert sum(x["runs"] for x in s) == 16 and all(0 <= x["solved_pct"] <= 100 for x in s)


def test_batch_file_from_the_command_line(tmp_path):
    p = tmp_path / "study.yaml"
    p.write_text(f"nhplan-batch: 1\nscenarios:\n  - maps: {MAPS / 'perpendicular.yaml'}\n    limit: 1\n"
                 f"planners: ['{QUICK}']\nseeds: [0, 1]\ntime: 3\n")
    r = run("batch", p, "--db", tmp_path / "f.db", "--workers", "1")
    assert r.exit_code == 0, r.output
    assert "2 runs recorded" in r.output
    r2 = run("batch", p, "--db", tmp_path / "f.db", "--workers", "1")
    assert r2.exit_code == 0 and "0 runs recorded" in r2.output and "2 were recorded before" in r2.output
    r3 = run("batch", p, "--db", tmp_path / "f.db", "--workers", "1", "--fresh")
    assert r3.exit_code == 0 and "2 runs recorded" in r3.output


def test_batch_help_teaches():
    for args in (["batch", "--help"], ["batch", "run", "--help"], ["batch", "report", "--help"]):
        r = run(*args)
        assert r.exit_code == 0 and "Example" in r.output


def _bad_db(tmp_path):
    p = tmp_path / "junk.db"
    p.write_bytes(b"\x00garbage" * 64)
    return p


@pytest.mark.parametrize("args, says", [
    (["batch", "nosuch.yaml"], "nosuch.yaml: no such file"),
    (["batch", "__MAPS__/parking.yaml", "--planner", "nhplan:restarts=x"], "expected int"),
    (["batch", "__MAPS__/parking.yaml", "--planner", "ompl:warp"], "unknown OMPL planner"),
    (["batch", "__MAPS__/parking.yaml", "--seeds", "2", "--seed-list", "1"], "not both"),
    (["batch", "__MAPS__/parking.yaml", "--seed-list", "1,a"], "whole numbers"),
    (["batch", "__MAPS__/parking.yaml", "--vehicle", "bus"], "unknown vehicle preset"),
    (["batch", "__MAPS__/parking.yaml", "--time", "nan"], "--time"),
    (["batch", "__MAPS__/parking.yaml", "--scen", "x.scen"], "MovingAI"),
    (["batch", "__MAPS__/parking.yaml", "--db", "__JUNK__"], "not usable as a results database"),
    (["batch", "__MAPS__/parking.yaml", "--db", "/nonexistent-dir/x.db"], "folder does not exist"),
    (["batch", "__MAPS__/parking.yaml", "--dask", "tcp://127.0.0.1:9"], "cannot reach the Dask scheduler"),
    (["batch", "report", "nosuch.db"], "nosuch.db: no such file"),
    (["batch", "report", "__JUNK__"], "not usable"),
    (["batch", "report", "__MAPS__/parking.yaml"], "not usable"),
    (["batch", "__HOSTILE__/pytag.yaml"], "constructor"),            # input is data: no Python tags
    (["batch", "__HOSTILE__/bomb-name.yaml"], "aliases"),           # a billion laughs stops at once
    (["batch", "__HOSTILE__/garbage.yaml"], "not a text"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, monkeypatch, args, says):
    monkeypatch.chdir(tmp_path)
    junk = _bad_db(tmp_path)
    hostile = DATA / "hostile" / "maps"
    a = [s.replace("__MAPS__", str(MAPS)).replace("__JUNK__", str(junk)).replace("__HOSTILE__", str(hostile))
         for s in args]
    r = run(*a)
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.startswith("Error")]
    assert len(lines) == 1 and says in lines[0], r.output
    assert "Traceback" not in r.output
    if "--db" not in a and "report" not in a:
        assert not (tmp_path / "nhplan-batch.db").exists()


def test_a_map_that_cannot_be_read_stops_the_batch_before_any_run(tmp_path):
    bad = tmp_path / "broken.map"
    bad.write_text("type octile\nheight 2\nwidth 2\nmap\n..\n")
    db = tmp_path / "x.db"
    r = run("batch", MAPS / "perpendicular.yaml", bad, "--db", db)
    assert r.exit_code == 2 and str(bad) in r.output and "expected 2 rows" in r.output
    assert not db.exists()


def test_invalid_queries_are_rows_with_their_status(tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text("nhplan: 1\nbounds: [0, 0, 20, 20]\nobstacles:\n  - circle: {center: [10, 10], radius: 2}\n"
                 "queries:\n  - {name: inside, start: [10, 10, 0], goal: [3, 3, 0]}\n"
                 "  - {name: goal-inside, start: [3, 3, 0], goal: [10, 10, 0]}\n"
                 "  - {name: fine, start: [3, 3, 0], goal: [16, 16, 90]}\n")
    db = tmp_path / "q.db"
    r = run("batch", m, "--planner", QUICK, "--db", db, "--workers", "1")
    assert r.exit_code == 0, r.output
    got = dict(sqlite3.connect(db).execute("SELECT query, nhplan_status FROM runs").fetchall())
    assert got == {"inside": "invalid-start", "goal-inside": "invalid-goal", "fine": "solved"}
