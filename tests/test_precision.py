"""The exact solver against 40-digit references where double precision is strained.

The reference is independent of motoride's numerics: the model's matrices are
evaluated from the SymPy derivation at 55 digits, and the response to the
paper's sinusoid is mpmath's matrix exponential of the augmented generator
``[[A, B c], [0, i omega]]`` at 50 digits.  Near 90 degrees of castor the fork
is 10^8 times stiffer than the tyres: the case where motoride once gave
25 m/s^2 for 6.644.
"""

from __future__ import annotations

import numpy as np
import pytest

import motoride

mp = pytest.importorskip("mpmath")
sp = pytest.importorskip("sympy")

pytestmark = pytest.mark.slow


def reference_acceleration(castor: str, time: float, output: str) -> float:
    """``output`` (an acceleration) at ``time`` on the paper's road, from 50-digit arithmetic."""
    from motoride.derivation.models import load

    mp.mp.dps = 50
    model = load("motorcycle")
    derivation = model.derive()
    values = {p.symbol: sp.Float(p.default, 60) for p in model.parameters}
    values[next(p.symbol for p in model.parameters if p.name == "castor_deg")] = sp.Rational(
        castor
    )

    def numeric(key):
        matrix = getattr(derivation, key).applyfunc(model.expand_definitions)
        return mp.matrix(matrix.evalf(55, subs=values).tolist())

    M, C, K, K_u, C_u = (numeric(key) for key in ("M", "C", "K", "K_u", "C_u"))
    n, m = M.rows, K_u.cols
    M_inv = mp.inverse(M)
    A = mp.zeros(2 * n, 2 * n)
    B = mp.zeros(2 * n, 2 * m)
    for i in range(n):
        A[i, n + i] = 1
    for block, target, offset in ((-M_inv * K, A, 0), (-M_inv * C, A, n)):
        for i in range(n):
            for j in range(n):
                target[n + i, offset + j] = block[i, j]
    for block, offset in ((M_inv * K_u, 0), (M_inv * C_u, m)):
        for i in range(n):
            for j in range(m):
                B[n + i, offset + j] = block[i, j]
    bike = motoride.model(castor_deg=float(castor))
    road = motoride.Sine()
    (group,) = road.excitation(tuple(bike.input_delays(road.speed))).groups
    forcing = B * mp.matrix([mp.mpc(complex(c)) for c in group.coeffs[0]])
    G = mp.zeros(2 * n + 1, 2 * n + 1)
    for i in range(2 * n):
        for j in range(2 * n):
            G[i, j] = A[i, j]
        G[i, 2 * n] = forcing[i]
    G[2 * n, 2 * n] = mp.mpc(group.rate)
    start = mp.zeros(2 * n + 1, 1)
    start[2 * n] = 1
    z = mp.expm(G * mp.mpf(time)) * start
    x = mp.matrix([mp.re(z[i]) for i in range(2 * n)])
    U = road.excitation(tuple(bike.input_delays(road.speed))).U(np.array([time]))[0]
    k = n + bike.index(output.partition(":")[2])
    value = (A * x)[k] + sum(B[k, j] * mp.mpf(float(U[j])) for j in range(2 * m))
    return float(mp.re(value))


@pytest.mark.parametrize("castor", ["27", "89.99", "89.999"])
def test_the_rider_peak_against_50_digits(castor):
    response = motoride.simulate(motoride.model(castor_deg=float(castor)), t_end=10.0)
    peak = response.peak("acceleration", "z_h")
    reference = reference_acceleration(castor, float(peak.time), "acceleration:z_h")
    # Trusted results are right to about 5e-7 of their scale (motoride.solve).
    assert peak.signed == pytest.approx(reference, rel=5e-7)
