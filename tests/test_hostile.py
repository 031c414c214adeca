"""Every input of the hostile report (``tests/data/hostile``, plus the large ones it describes,
generated here) and every command it ran: each ends with exit status 0, 1, 2 or 3 as
``hostile_cases`` says, with at most one line on stderr (exactly one, ``Error: ...``, when it
fails), never a traceback, never a hang, and without writing a file it was not asked for."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

from conftest import HOSTILE
from hostile_cases import commands, make_generated

#: a command still running after this is a hang (the target is 10 s; the suite runs two at once)
HANG = 30.0


@pytest.fixture(scope="session")
def hostile_runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("hostile")
    work = base / "work"
    shutil.copytree(HOSTILE, work)
    make_generated(work)
    before = {p.relative_to(base) for p in base.rglob("*")}
    cases = commands(work)

    def run(case):
        cid, argv, *_ = case
        t0 = time.perf_counter()
        try:
            r = subprocess.run([sys.executable, "-m", "nhplan", *argv], cwd=work, capture_output=True, text=True,
                               timeout=HANG, stdin=subprocess.DEVNULL)
            return cid, r.returncode, r.stdout, r.stderr, time.perf_counter() - t0
        except subprocess.TimeoutExpired:
            return cid, None, "", "", time.perf_counter() - t0
    # numba compiles its kernels once after an install (20-47 s on this machine) and caches them:
    # once here, before the clock of any case starts, not in two cases at once. In the cases'
    # folder, so that it is the nhplan they import (from the checkout's root, ``-c`` imports the
    # source tree, whose cache is not the installed package's: the first two plan cases then
    # compiled everything at once and passed 30 s on a slow day)
    subprocess.run([sys.executable, "-c", "from nhplan.collision import warm_up; warm_up()"], check=True,
                   capture_output=True, cwd=work)
    with ThreadPoolExecutor(2) as ex:
        results = {r[0]: r for r in ex.map(run, cases)}
    after = {p.relative_to(base) for p in base.rglob("*")}
    return {c[0]: c for c in cases}, results, after - before, work


def _ids():
    # the ids only need the file names: list them from the shipped folder
    return [c[0] for c in commands(HOSTILE)]


@pytest.mark.parametrize("cid", _ids())
def test_hostile_input(hostile_runs, cid):
    cases, results, _, _ = hostile_runs
    _, argv, codes, words, _ = cases[cid]
    _, rc, out, err, secs = results[cid]
    assert rc is not None, f"nhplan {' '.join(argv)} did not finish within {HANG:g} s"
    assert "Traceback" not in err and "Traceback" not in out
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc in codes, f"exit {rc}, expected {codes}: {err.strip()[:300]}"
    if rc == 0:
        assert not lines, err
    elif rc == 1:       # no result: the status is in the output, and one line on stderr says which
        assert len(lines) == 1, err
    else:
        assert len(lines) == 1 and lines[0].startswith("Error: "), err
    if words:
        assert words in err, err


def test_hostile_inputs_write_nothing_they_were_not_asked_for(hostile_runs):
    cases, _, new, work = hostile_runs
    allowed = {name for c in cases.values() for name in c[4]}
    stray = {str(p) for p in new if p.name not in allowed}
    assert not stray
    # the system file whose formula called __import__ wrote no marker anywhere
    assert not list(work.parent.rglob("pwned-marker*"))
    assert not list(work.parent.parent.glob("escaped-query*"))
