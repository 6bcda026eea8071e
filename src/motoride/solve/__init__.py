"""The exact solver of ``x' = A x + B U(t)`` for the road excitations of motoride.

:func:`solve` returns a :class:`Solution`: the state on a time grid and the
continuous solution between its samples; :func:`refine_peak` finds a peak of
any linear output of it.  See :mod:`motoride.solve.solution` for the methods.
"""

from motoride.errors import SolverError
from motoride.solve.peaks import refine_peak, refine_peaks
from motoride.solve.solution import METHODS, Solution, solve

__all__ = ["METHODS", "Solution", "SolverError", "refine_peak", "refine_peaks", "solve"]
