"""The public API at the top of the package, and the numpydoc examples of the modules that
have them, run as doctests (from the repository's root, where the examples' maps are)."""

from __future__ import annotations

import doctest
import importlib

import pytest

from conftest import ROOT

MODULES = ["nhplan", "nhplan.expr", "nhplan.budget", "nhplan.geometry", "nhplan.collision",
           "nhplan.analysis.rank", "nhplan.analysis.lie"]


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name, monkeypatch):
    monkeypatch.chdir(ROOT)
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.attempted > 0 and res.failed == 0


def test_the_api_names_resolve():
    import nhplan
    for name in nhplan.__all__:
        assert getattr(nhplan, name) is not None
    with pytest.raises(AttributeError):
        nhplan.no_such_thing
