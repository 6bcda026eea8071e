"""The test systems of the solver's tests (``test_solve*.py``): first-order forms of
second-order models, a quarter car, a half car and a single degree of freedom, the
roads they are driven over, and the error measure they are compared by."""

from __future__ import annotations

import numpy as np

from motoride.roads import Bump, Profile, Sine


def first_order(M, C, K, K_u, C_u):
    """A, B of x = (q, q'), U = (u, u') for M q'' + C q' + K q = K_u u + C_u u' (any batch)."""
    M, C, K, K_u, C_u = (np.asarray(a, dtype=float) for a in (M, C, K, K_u, C_u))
    n, m = K.shape[-1], K_u.shape[-1]
    batch = np.broadcast_shapes(*(a.shape[:-2] for a in (M, C, K, K_u, C_u)))
    minv = np.linalg.inv(M)
    A = np.zeros(batch + (2 * n, 2 * n))
    A[..., :n, n:] = np.eye(n)
    A[..., n:, :n] = -minv @ K
    A[..., n:, n:] = -minv @ C
    B = np.zeros(batch + (2 * n, 2 * m))
    B[..., n:, :m] = minv @ K_u
    B[..., n:, m:] = minv @ C_u
    return A, B


def quarter_car(k_s=30000.0, c_t=500.0, m_s=96.0, m_u=20.0, c_s=1490.0, k_t=141000.0):
    """Second-order matrices of the 2-DOF quarter car, q = (z_s, z_u), u = road height."""
    k_s = np.asarray(k_s, float)[..., None, None]
    M = np.diag([m_s, m_u])
    K = np.array([[1.0, -1.0], [-1.0, 1.0]]) * k_s + np.diag([0.0, k_t])
    C = np.array([[c_s, -c_s], [-c_s, c_s + c_t]])
    K_u = np.array([[0.0], [k_t]])
    C_u = np.array([[0.0], [c_t]])
    return M, C, K, K_u, C_u


def half_car(k_f=20000.0, c_t=300.0):
    """4-DOF half car q = (z, pitch, z_f, z_r), two road inputs (front, rear), from elements."""
    m_b, i_b, m_f, m_r = 1200.0, 2100.0, 40.0, 45.0
    a, b = 1.2, 1.5
    k_f = np.asarray(k_f, dtype=float)[..., None, None]
    # (stiffness, damping, elongation row on q, elongation row on u)
    elements = [
        (k_f, 1300.0, [1.0, -a, -1.0, 0.0], [0.0, 0.0]),  # front suspension
        (22000.0, 1500.0, [1.0, b, 0.0, -1.0], [0.0, 0.0]),  # rear suspension
        (180000.0, c_t, [0.0, 0.0, 1.0, 0.0], [1.0, 0.0]),  # front tyre
        (190000.0, c_t, [0.0, 0.0, 0.0, 1.0], [0.0, 1.0]),  # rear tyre
    ]
    K, C, K_u, C_u = 0.0, 0.0, 0.0, 0.0
    for k, c, lq, lu in elements:
        lq, lu = np.array(lq), np.array(lu)
        K = K + k * np.outer(lq, lq)
        C = C + c * np.outer(lq, lq)
        K_u = K_u + k * np.outer(lq, lu)
        C_u = C_u + c * np.outer(lq, lu)
    M = np.diag([m_b, i_b, m_f, m_r])
    return M, C, K, K_u, C_u


def sdof(m=250.0, c=1000.0, k=16000.0, k_u=None, c_u=0.0):
    """m q'' + c q' + k q = k_u u + c_u u' (k_u = k by default)."""
    k_u = k if k_u is None else k_u
    return first_order([[m]], [[c]], [[k]], [[k_u]], [[c_u]])


def peak_error(x, reference):
    """Largest deviation relative to the peak of the reference, per state, worst state."""
    scale = np.max(np.abs(reference), axis=-2)
    return float(np.max(np.max(np.abs(x - reference), axis=-2) / scale))


T_GRID = np.linspace(0.0, 2.0, 2001)
SPEED = 10.0
WHEELBASE_DELAY = 0.27  # s, a multiple of the grid step
DELAYS = (0.0, WHEELBASE_DELAY)


def road_profile():
    # Knots every 0.25 m = 0.025 s at 10 m/s: on the 1 ms grid for both wheels.
    x = np.arange(0.0, 25.0, 0.25)
    rng = np.random.default_rng(7)
    return Profile(x, 0.01 * rng.standard_normal(x.size), SPEED)


ROADS = {
    "sine-paper": Sine(xi_0=0.02, wavelength=7.0, speed=SPEED, rear_input="paper"),
    "sine-delay": Sine(xi_0=0.02, wavelength=7.0, speed=SPEED, rear_input="delay"),
    "bump": Bump(height=0.05, length=0.5, speed=SPEED, start=1.0),
    "profile": road_profile(),
}
