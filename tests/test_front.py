"""Fronts of two objectives: the hypervolume against hand-computed areas and pymoo's, the
adaptive front on a problem whose front is known in closed form, and the motorcycle's
front against a brute-force grid."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from motoride.design.front import adaptive_front, hypervolume, normalised


def test_hypervolume_of_a_staircase_by_hand():
    # Rectangles to the reference (4, 4): (4-1)(4-3) + (4-2)(3-2) + (4-3)(2-1) = 3 + 2 + 1.
    points = [(2.0, 2.0), (1.0, 3.0), (3.0, 1.0)]
    assert hypervolume(points, (4.0, 4.0)) == pytest.approx(6.0, rel=1e-15)
    # A dominated point and one beyond the reference add nothing.
    more = points + [(2.5, 2.5), (5.0, 0.5), (0.5, 4.0)]
    assert hypervolume(more, (4.0, 4.0)) == pytest.approx(6.0, rel=1e-15)
    assert hypervolume([(0.0, 0.0)], (1.0, 2.0)) == pytest.approx(2.0, rel=1e-15)
    assert hypervolume([], (1.0, 1.0)) == 0.0


def test_hypervolume_agrees_with_pymoo():
    pymoo_hv = pytest.importorskip("pymoo.indicators.hv")
    rng = np.random.default_rng(3)
    points = rng.random((60, 2))
    reference = np.array([1.1, 1.2])
    expected = pymoo_hv.HV(ref_point=reference)(points)
    assert hypervolume(points, reference) == pytest.approx(expected, rel=1e-12)


def test_normalised_maps_ideal_and_nadir():
    out = normalised([(1.0, 10.0), (3.0, 30.0), (2.0, 20.0)], (1.0, 10.0), (3.0, 30.0))
    np.testing.assert_allclose(out, [(0, 0), (1, 1), (0.5, 0.5)])


# Two convex quadratics f_i(z) = |z - c_i|^2 on the plane: the Pareto set is the segment
# from c_1 to c_2, where sqrt(f1) + sqrt(f2) = |c_2 - c_1|.  Scaled so that the front is
# steep at one end: f2 is weighted by w, the front sqrt(f1) + sqrt(f2 / w) = d.
C1, C2, W = np.array([0.2, 0.3]), np.array([0.9, 0.7]), 30.0
D = float(np.linalg.norm(C2 - C1))


def _objectives(z):
    z = np.asarray(z)
    return float(np.sum((z - C1) ** 2)), float(W * np.sum((z - C2) ** 2))


def _gradients(z):
    return 2.0 * (z - C1), 2.0 * W * (z - C2)


def _solve(z0, index, epsilon):
    other = 1 - index
    result = minimize(
        lambda z: _objectives(z)[index],
        z0,
        jac=lambda z: _gradients(z)[index],
        method="SLSQP",
        constraints=[
            {
                "type": "ineq",
                "fun": lambda z: epsilon - _objectives(z)[other],
                "jac": lambda z: -_gradients(z)[other],
            }
        ],
        options={"ftol": 1e-13, "maxiter": 200},
    )
    return result.x if _objectives(result.x)[other] <= epsilon * (1 + 1e-9) else None


def test_adaptive_front_lies_on_the_closed_form_front_and_covers_it():
    points = adaptive_front(_objectives, _solve, C1, C2, 17)
    assert len(points) == 17
    f = np.array([_objectives(z) for z in points])
    # Every point on the front: on the segment, sqrt(f1) + sqrt(f2 / w) = d.
    np.testing.assert_allclose(np.sqrt(f[:, 0]) + np.sqrt(f[:, 1] / W), D, rtol=1e-7)
    # Ordered from the first objective's optimum to the second's.
    assert np.all(np.diff(f[:, 0]) > 0) and np.all(np.diff(f[:, 1]) < 0)
    # Where the front bends: more hypervolume than as many points at evenly spaced
    # levels of f2 (the closed form's), and no gap's box as large as their largest.
    n = normalised(f, (f[0, 0], f[-1, 1]), (f[-1, 0], f[0, 1]))
    t = 1.0 - np.sqrt(np.linspace(1.0, 0.0, 17))  # evenly spaced levels of f2
    grid = np.column_stack([(t * D) ** 2, W * ((1 - t) * D) ** 2])
    grid_n = normalised(grid, (0.0, 0.0), (D**2, W * D**2))
    np.testing.assert_allclose(grid_n[[0, -1]], n[[0, -1]], atol=1e-9)
    assert hypervolume(n, (1.1, 1.1)) > hypervolume(grid_n, (1.1, 1.1)) + 1e-3

    def largest_box(p):
        d = np.abs(np.diff(p, axis=0))
        return float(np.max(d[:, 0] * d[:, 1]))

    assert largest_box(n) < 0.5 * largest_box(grid_n)


def test_a_gap_that_cannot_be_split_is_left_and_the_front_ends():
    points = adaptive_front(_objectives, lambda z0, index, epsilon: None, C1, C2, 9)
    assert len(points) == 2
    same = adaptive_front(_objectives, _solve, C1, C1, 9)
    assert len(same) == 1


SEAT_FRONT = """
model = "motorcycle"
[road]
kind = "iso8608"
class = "C"
speed = [13.88]
[optimize]
objective = ["spectral_a_w:rider", "spectral_rms:deflection:seat"]
starts = 2
points = 7
[optimize.free]
k_v = [5000, 40000]
c_v = [50, 2000]
"""


@pytest.mark.slow
def test_motorcycle_front_is_not_dominated_by_a_grid(tmp_path):
    from motoride.design.optimum import optimize
    from motoride.design.problem import problem, values_on
    from motoride.study.definition import read

    path = tmp_path / "front.toml"
    path.write_text(SEAT_FRONT)
    result = optimize(str(path))
    first, second = "spectral_a_w:rider", "spectral_rms:deflection:seat"
    front = np.array([[p[first], p[second]] for p in result.front])
    assert len(front) == 7
    k, c = np.meshgrid(np.linspace(5000, 40000, 121), np.linspace(50, 2000, 121))
    grid = values_on(problem(read(str(path))), {"k_v": k.ravel(), "c_v": c.ravel()})
    g1, g2 = np.ravel(grid[first]), np.ravel(grid[second])
    for f1, f2 in front:
        # No design of the grid is better in both objectives by more than rounding.
        better = (g1 < f1 * (1 - 1e-7)) & (g2 < f2 * (1 - 1e-7))
        assert not np.any(better), (f1, f2)
