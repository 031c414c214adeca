"""Controllability analysis: Lie brackets, growth vector, P. Hall bases, Brockett's condition.

>>> from nhplan.analysis import analyze, get_system
>>> analyze(get_system("trailers:1")).growth_vector
[2, 3, 4]
"""

from nhplan.analysis.brockett import brockett_condition
from nhplan.analysis.hall import grayson_grossman, hall_basis, sizes, to_string, witt_dimension
from nhplan.analysis.lie import Analysis, Brackets, analyze, filtration, lie_bracket
from nhplan.analysis.rank import numerical_rank
from nhplan.analysis.systems import System, get_system, load_system_file, system_names

__all__ = ["analyze", "Analysis", "Brackets", "filtration", "lie_bracket", "numerical_rank", "brockett_condition",
           "hall_basis", "witt_dimension", "sizes", "to_string", "grayson_grossman", "System", "get_system",
           "load_system_file", "system_names"]
