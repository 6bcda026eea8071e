"""A model file's piecewise-linear suspension elements, as hinges of its state space.

A damper with bump and rebound coefficients (and a blow-off knee), or a preloaded
spring that tops out, is linear between thresholds of one signal: the deflection's
rate for a damper, the deflection for a spring.  Each threshold is a *hinge*: beyond it
(below it for a ``low`` hinge) a force ``-k (s - s_0)`` acts along a direction ``b`` of
the state, so that ``x' = A x + B U - k b (c x - s_0)`` with ``c`` the signal's row.
The force stays continuous across every threshold.  :class:`~motoride.simulation.
elements.Elements` watches the hinges as it watches stops.

A damper on ``deflection:<suspension>``, whose Rayleigh function holds
``lambda c0 (G q')^2 / 2`` (``c0`` its linear coefficient, ``G`` the deflection's row),
gives the generalized force ``-lambda G^T F(v)`` with ``v = G q'`` and

    F(v) = c_r v + (c_b - c_r) min(v, 0)
               + (c_bb - c_b) min(v + v_k, 0) + (c_rb - c_r) max(v - v_k, 0),

so the linear model changes by ``c_r - c0`` everywhere (:func:`base_change`) and by one
hinge at 0 and one at each knee.  A preloaded spring of stiffness ``k_d = lambda k`` on
its deflection reaches full extension at ``-d_s - F_p / k_d`` from its static position
(``d_s`` its static deflection): one hinge there, of the top-out's stiffness.

A damper's hinge changes its piece once the rate is :data:`RATE_BAND` past its
threshold, on either side (a band of twice that where it keeps the piece it has).  A
vehicle at rest sits exactly on its bump/rebound threshold, and a road that starts to
move it (a bump's cosine, whose second derivative jumps) moves every rate away from
zero only as the third power of time or slower: below the closed form's rounding for
the first microsecond and far below its curvature bound for milliseconds, so no
crossing there can be proved or refuted, and the threshold taken exactly makes the
solver chatter on it or give up.  The force is continuous at every threshold, so the
band changes it by at most ``|c_b - c_r| RATE_BAND`` at any time.
"""

from __future__ import annotations

import numpy as np

from motoride.errors import SimulationError

__all__ = [
    "RATE_BAND",
    "base_change",
    "damper_hinges",
    "has_pieces",
    "piecewise",
    "top_out_gap",
]

RATE_BAND = 1e-7
"""How far past a damper's threshold its rate goes before the damper changes piece,
in the deflection's unit per second (m/s): ``|c_b - c_r| * RATE_BAND`` N at most."""


def _per_set(model, value) -> np.ndarray:
    return np.broadcast_to(np.asarray(value, dtype=float), model.shape).reshape(model.size)


def _row(model, suspension: str) -> np.ndarray:
    """The deflection's row G on q, (nb, n)."""
    n = model.n
    c, _ = model.output_matrices(f"deflection:{suspension}")
    return np.asarray(c, dtype=float).reshape(model.size, 2 * n)[:, :n]


def _factor_direction(model, parameter: str, which: str, G: np.ndarray):
    """``lambda G^T`` (nb, n) and ``lambda`` (nb,) of the element whose linear
    coefficient is ``parameter`` in matrix ``which`` ("C" or "K")."""
    n = model.n
    dX = np.asarray(getattr(model.derivative(parameter), which), dtype=float)
    dX = dX.reshape(model.size, n, n)
    norm = np.einsum("bi,bi->b", G, G)
    lam_g = np.einsum("bij,bj->bi", dX, G) / norm[:, None]
    return lam_g, np.einsum("bi,bi->b", lam_g, G) / norm


def _values(model, names) -> list:
    return [None if name is None else _per_set(model, model.parameters[name]) for name in names]


def base_change(model) -> np.ndarray:
    """The change of A from the linear model's dampers to their rebound coefficients,
    (nb, 2n, 2n): ``[0, M^-1 lambda G^T] (c_r - c0) [0, G]``."""
    n, nb = model.n, model.size
    out = np.zeros((nb, 2 * n, 2 * n))
    for spec in model.dampers:
        c0, c_r = _values(model, (spec.coefficient, spec.rebound))
        if not np.any(c_r != c0):
            continue
        G = _row(model, spec.suspension)
        lam_g, _ = _factor_direction(model, spec.coefficient, "C", G)
        minv = np.linalg.inv(np.asarray(model.M, dtype=float).reshape(nb, n, n))
        b = np.einsum("bij,bj->bi", minv, lam_g)
        out[:, n:, n:] += np.einsum("b,bi,bj->bij", c_r - c0, b, G)
    return out


def damper_hinges(model, spec) -> list[tuple]:
    """A damper's hinges on its deflection's rate v: ``(what, low, threshold, k)``, the
    slope changing by k (N s/m, each (nb,)) below (``low``) or above the threshold (m/s);
    a hinge whose slope changes by nothing in every set is left out.  Below the first
    hinge's threshold (v < 0) the damper's slope is ``bump``, above it ``rebound``."""
    c0, c_b, c_r, knee, c_bb, c_rb = _values(
        model,
        (
            spec.coefficient,
            spec.bump,
            spec.rebound,
            spec.knee,
            spec.bump_blowoff,
            spec.rebound_blowoff,
        ),
    )
    hinges = [("bump", True, 0.0 * c0, c_b - c_r)]
    if knee is not None and c_bb is not None:
        hinges.append(("bump blow-off", True, -knee, c_bb - c_b))
    if knee is not None and c_rb is not None:
        hinges.append(("rebound blow-off", False, knee, c_rb - c_r))
    return [h for h in hinges if np.any(h[3] != 0.0)]


def top_out_gap(spec, rest: np.ndarray, k_d: np.ndarray, preload: np.ndarray) -> np.ndarray:
    """A preloaded spring's travel from rest to full extension, m, (nb,): its force
    ``-k_d d`` (``d`` its deflection, zero where the spring is free, ``rest`` its value at
    rest, ``k_d`` its stiffness on it) falls to the preload at ``d = -preload / k_d``.

    Raises
    ------
    SimulationError
        A preload at or above the spring's static load (topped out at rest).
    """
    gap = -rest - preload / k_d
    if not np.all(gap > 0.0):
        worst = int(np.argmin(gap))
        raise SimulationError(
            f"spring {spec.suspension}: preload {spec.preload} = {float(preload[worst])!r} N is "
            f"not allowed: it must be below the static load the spring carries "
            f"({-rest[worst] * k_d[worst]:.6g} N), or the suspension sits "
            "topped out at rest"
        )
    return gap


def piecewise(model) -> list[tuple]:
    """Every hinge of ``model``'s dampers and springs: ``(name, low, c, b, k, s_0, band)``
    with c and b of shape (nb, 2n), k and s_0 (nb,), band the signal's distance past
    s_0 at which the hinge switches (:data:`RATE_BAND` for a damper, 0 for a spring); a
    damper's hinge whose slope changes by nothing in every set is left out."""
    n, nb = model.n, model.size
    minv = None
    out = []
    for spec in model.dampers:
        hinges = damper_hinges(model, spec)
        if not hinges:
            continue
        G = _row(model, spec.suspension)
        lam_g, _ = _factor_direction(model, spec.coefficient, "C", G)
        if minv is None:
            minv = np.linalg.inv(np.asarray(model.M, dtype=float).reshape(nb, n, n))
        b = np.zeros((nb, 2 * n))
        b[:, n:] = np.einsum("bij,bj->bi", minv, lam_g)
        c = np.zeros((nb, 2 * n))
        c[:, n:] = G
        for what, low, threshold, k in hinges:
            name = f"{spec.suspension} damper {what}"
            out.append((name, low, c, b, k, threshold, RATE_BAND))
    for spec in model.springs:
        k, preload, top_out = _values(model, (spec.stiffness, spec.preload, spec.top_out))
        G = _row(model, spec.suspension)
        _, lam = _factor_direction(model, spec.stiffness, "K", G)
        rest = np.reshape(model.static_outputs(f"deflection:{spec.suspension}"), nb)
        gap = top_out_gap(spec, rest, lam * k, preload)
        if minv is None:
            minv = np.linalg.inv(np.asarray(model.M, dtype=float).reshape(nb, n, n))
        b = np.zeros((nb, 2 * n))
        b[:, n:] = np.einsum("bij,bj->bi", minv, G)
        c = np.zeros((nb, 2 * n))
        c[:, :n] = G
        out.append((f"{spec.suspension} spring top-out", False, c, b, top_out, gap, 0.0))
    return out


def has_pieces(model) -> bool:
    """Whether ``model``'s dampers or springs make it piecewise linear in some set: a
    spring always (its top-out), a damper whose pieces are not all its linear
    coefficient (else the model is the linear one and is solved as such)."""
    if model.springs:
        return True
    for spec in model.dampers:
        names = (spec.bump, spec.rebound, spec.bump_blowoff, spec.rebound_blowoff)
        c0 = np.asarray(model.parameters[spec.coefficient])
        for name in names:
            if name is not None and np.any(np.asarray(model.parameters[name]) != c0):
                return True
    return False
