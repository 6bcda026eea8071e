"""The Pareto front of two objectives, point by point where its gaps are widest, and the
hypervolume it covers.

:func:`adaptive_front` starts from the front's two ends (each objective at its least)
and puts each next point in the widest gap between neighbours: the one whose box (the
rectangle the two neighbours span) has the largest area in objective space normalised
by the ends' range, the most hypervolume the front can leave uncovered there.  The
objective the gap spans more widely is bounded at the gap's middle (an epsilon
constraint) and the other minimised, warm-started halfway between the neighbours.
Evenly spaced levels of one objective leave a front's steep end and its knee with few
points; bisecting the widest gap, in whichever objective it is widest, puts them where
the front bends, and each solve starts a short step from its answer.

:func:`hypervolume` is the area that a set of points dominates, up to a reference
point (both objectives minimised): the measure by which fronts are compared.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["adaptive_front", "hypervolume", "normalised"]

Objectives = Callable[[np.ndarray], tuple[float, float]]
"""``objectives(z) -> (f1, f2)``."""
Solve = Callable[[np.ndarray, int, float], "np.ndarray | None"]
"""``solve(z0, index, epsilon) -> z``: objective ``index`` minimised from ``z0`` with the
other at most ``epsilon`` (and every constraint of the problem); None where no design
meets them."""

_SAME = 1e-9
"""Normalised distance below which two points of the front are the same point."""


def hypervolume(points: Sequence[Sequence[float]], reference: Sequence[float]) -> float:
    """Area dominated by ``points`` (n, 2) and bounded by ``reference`` (2,), both
    objectives minimised: points that do not dominate the reference add nothing.

    The points sorted by the first objective, the non-dominated staircase is summed
    rectangle by rectangle.
    """
    ref = np.asarray(reference, dtype=float)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    pts = pts[np.all(pts < ref, axis=1)]
    if not len(pts):
        return 0.0
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]
    area, level = 0.0, ref[1]
    for f1, f2 in pts:
        if f2 < level:
            area += (ref[0] - f1) * (level - f2)
            level = f2
    return float(area)


def normalised(points, ideal, nadir) -> np.ndarray:
    """``points`` (n, 2) mapped so that ``ideal`` is (0, 0) and ``nadir`` (1, 1)."""
    ideal, nadir = np.asarray(ideal, dtype=float), np.asarray(nadir, dtype=float)
    span = np.where(nadir > ideal, nadir - ideal, 1.0)
    return (np.asarray(points, dtype=float) - ideal) / span


def adaptive_front(
    objectives: Objectives, solve: Solve, first: np.ndarray, second: np.ndarray, points: int
) -> list[np.ndarray]:
    """Points of the Pareto front from ``first`` (the first objective's optimum) to
    ``second`` (the second's), at most ``points`` of them, each next one in the widest
    gap (see the module docstring).  A gap whose solve fails, or finds no new point
    inside it, is left as it is.

    Returns
    -------
    list of ndarray
        The points' variables, the first objective increasing along the list.
    """
    front = [(np.asarray(first, dtype=float), objectives(first))]
    end = (np.asarray(second, dtype=float), objectives(second))
    if not np.allclose(front[0][1], end[1], rtol=_SAME, atol=0.0):
        front.append(end)
    ideal = (front[0][1][0], front[-1][1][1])
    nadir = (front[-1][1][0], front[0][1][1])
    closed: set[tuple] = set()  # gaps a solve could not split
    attempts = 0
    while len(front) < points and attempts < 3 * points:
        gaps = [
            (_gap(front[i][1], front[i + 1][1], ideal, nadir), i)
            for i in range(len(front) - 1)
            if _key(front[i], front[i + 1]) not in closed
        ]
        if not gaps:
            break
        area, i = max(gaps)
        if area <= _SAME**2:
            break
        attempts += 1
        (left, f_a), (right, f_b) = front[i], front[i + 1]
        wide = normalised([f_a, f_b], ideal, nadir)
        if abs(wide[1, 0] - wide[0, 0]) >= abs(wide[0, 1] - wide[1, 1]):
            # Wider in the first objective: bound it at the gap's middle, minimise the
            # second (and the other way round).
            index, epsilon = 1, 0.5 * (f_a[0] + f_b[0])
        else:
            index, epsilon = 0, 0.5 * (f_a[1] + f_b[1])
        z = solve(0.5 * (left + right), index, float(epsilon))
        found = None if z is None else objectives(z)
        if found is None or not _inside(found, f_a, f_b, ideal, nadir):
            closed.add(_key(front[i], front[i + 1]))
            continue
        front.insert(i + 1, (np.asarray(z, dtype=float), found))
    return [z for z, _ in front]


def _gap(f_a, f_b, ideal, nadir) -> float:
    """The area of the box that neighbours a and b span in normalised objective space:
    the most hypervolume the front can leave uncovered between them."""
    a, b = normalised([f_a, f_b], ideal, nadir)
    return float(abs((a - b)[0] * (a - b)[1]))


def _distance(f_a, f_b, ideal, nadir) -> float:
    a, b = normalised([f_a, f_b], ideal, nadir)
    return float(np.hypot(*(a - b)))


def _inside(found, f_a, f_b, ideal, nadir) -> bool:
    """Whether ``found`` is a new point of the front in the gap between neighbours a and
    b (a with the smaller first objective): inside the box they span, distinct from
    both."""
    if not (f_a[0] <= found[0] <= f_b[0] and f_b[1] <= found[1] <= f_a[1]):
        return False
    return min(_distance(found, f_a, ideal, nadir), _distance(found, f_b, ideal, nadir)) > _SAME


def _key(a, b) -> tuple:
    return (tuple(a[1]), tuple(b[1]))
