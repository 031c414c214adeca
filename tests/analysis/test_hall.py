"""P. Hall bases against Witt's formula, the thesis' B1 ... B14, and Theorem 6.1."""

import itertools

import numpy as np
import pytest

from nhplan.analysis import analyze, get_system
from nhplan.analysis.hall import hall_basis, length, nested_form, sizes, to_string, witt_dimension

THESIS_B = ["X", "Y", "[X,Y]", "[X,[X,Y]]", "[Y,[X,Y]]", "[X,[X,[X,Y]]]", "[Y,[X,[X,Y]]]", "[Y,[Y,[X,Y]]]",
            "[X,[X,[X,[X,Y]]]]", "[Y,[X,[X,[X,Y]]]]", "[Y,[Y,[X,[X,Y]]]]", "[Y,[Y,[Y,[X,Y]]]]",
            "[[X,Y],[X,[X,Y]]]", "[[X,Y],[Y,[X,Y]]]"]      # thesis §6.3


def test_sizes_match_the_published_counts():
    assert sizes(hall_basis(2, 6)) == [2, 1, 2, 3, 6, 9]
    assert sizes(hall_basis(3, 6)) == [3, 3, 8, 18, 48, 116]


@pytest.mark.parametrize("m,k", [(2, 8), (3, 5), (4, 4), (5, 3)])
def test_sizes_match_witt(m, k):
    assert sizes(hall_basis(m, k)) == [witt_dimension(m, L) for L in range(1, k + 1)]


def test_degree_five_two_generators_is_the_thesis_basis():
    assert [to_string(w) for w in hall_basis(2, 5)] == THESIS_B


def test_three_generators_degree_three_omits_the_jacobi_dependent_bracket():
    names = [to_string(w) for w in hall_basis(3, 3)]
    assert "[X,[Y,Z]]" not in names            # thesis: the Jacobi identity makes it dependent
    assert "[Y,[X,Z]]" in names and "[Z,[X,Y]]" in names


@pytest.mark.parametrize("m,k", [(2, 6), (3, 4)])
def test_hall_conditions_hold(m, k):
    basis = hall_basis(m, k)
    idx = {w: i for i, w in enumerate(basis)}
    assert basis[:m] == list(range(m))                                   # PH1
    assert all(length(a) <= length(b) for a, b in zip(basis, basis[1:]))   # PH2
    for w in basis[m:]:                                                    # PH3
        a, b = w
        assert idx[a] < idx[b]
        assert isinstance(b, int) or idx[b[0]] <= idx[a]
    # and nothing PH3 admits is missing
    for a, b in itertools.product(basis, basis):
        if length(a) + length(b) <= k and idx[a] < idx[b] and (isinstance(b, int) or idx[b[0]] <= idx[a]):
            assert (a, b) in idx


def test_nested_form_of_thesis_elements():
    basis = hall_basis(2, 5)
    assert nested_form(basis[12], basis) == [2, 0, 0, 1]     # B13 = [B3, [X, [X, Y]]]


@pytest.mark.parametrize("k,expected", [(3, [2, 3, 5]), (4, [2, 3, 5, 8]), (5, [2, 3, 5, 8, 14])])
def test_grayson_grossman_fields_have_maximum_growth(k, expected):
    # Theorem 6.1: they generate the free nilpotent Lie algebra; the growth is Witt's cumulative sums
    assert list(np.cumsum([witt_dimension(2, L) for L in range(1, k + 1)])) == expected
    a = analyze(get_system(f"nilpotent:{k}"), depth=k)
    assert a.growth_vector == expected and a.regular and a.controllable
    assert a.degree_of_nonholonomy == k - 1
