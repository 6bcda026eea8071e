"""ISO 2631-1 weighting filters integrated with a non-linear model, in the loop.

The weighting's state-space form (:func:`motoride.comfort.weighting.weighting_state_space`,
``z' = A_w z + B_w a``, ``a_w = C_w z + D_w a``) is integrated with the model, driven by
the model's own acceleration ``a = q''_i`` at every evaluation of x': every member of a
run carries its filters' states after its own (q, q'), through the same solver,
restarts, events (a tyre leaving the road, a stop, a damper's piece) and tolerances as
the response (:func:`~motoride.simulation.nonlinear.solve_nonlinear` with
``filters``), so a_w (and the VDV and MTVV made of it) follows the solver's tolerance
and not the sample spacing, as the linear engine's exact weighting does.  The filters
start at rest at t = 0.

:class:`Filters` is the one home of the augmented system: its rates, the Jacobian's
extra rows and the weighted signals read off the integrated states.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from motoride.comfort.weighting import weighting_state_space

__all__ = ["Filters"]


class Filters:
    """The weighting filters of ``channels`` on a model of ``n`` coordinates.

    Parameters
    ----------
    model : NonlinearModel
        Names the coordinates (:meth:`~motoride.models.nonlinear.NonlinearModel.index`).
    channels : sequence of (str, str)
        ``(coordinate, weighting)`` pairs: the acceleration of ``coordinate`` (m/s^2, or
        rad/s^2 for a rotation) weighted by ``weighting`` (``"Wk"``, ``"Wd"``, ...).

    Attributes
    ----------
    size : int
        K, the filters' states of one member (the sum of every filter's order).
    A : ndarray, (K, K)
        Block diagonal: each filter's A_w.
    B : ndarray, (K, n)
        The accelerations q'' (n) into the filters' states.
    C : ndarray, (channels, K)
    D : ndarray, (channels, n)
        ``a_w = C z + D q''``, each channel's weighted signal.
    """

    def __init__(self, model, channels: Sequence[tuple[str, str]]):
        self.channels = tuple((str(c), str(w)) for c, w in channels)
        n = model.n
        parts = [weighting_state_space(w) for _, w in self.channels]
        self.size = sum(p[0].shape[0] for p in parts)
        K = self.size
        self.A, self.B = np.zeros((K, K)), np.zeros((K, n))
        self.C, self.D = np.zeros((len(parts), K)), np.zeros((len(parts), n))
        first = 0
        for c, ((coordinate, _), (A_w, B_w, C_w, D_w)) in enumerate(
            zip(self.channels, parts, strict=True)
        ):
            i, k = model.index(coordinate), A_w.shape[0]
            block = slice(first, first + k)
            self.A[block, block] = A_w
            self.B[block, i] = B_w
            self.C[c, block] = C_w
            self.D[c, i] = D_w
            first += k

    def __bool__(self) -> bool:
        return self.size > 0

    def rates(self, z: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """z' of every member, (nb, K), from its filters' states z (nb, K) and q'' (nb, n)."""
        return z @ self.A.T + qdd @ self.B.T

    def jacobian(self, A: np.ndarray, width: int) -> np.ndarray:
        """Each member's Jacobian of (x', z') by (x, z), (nb, width, width), from the
        model's dx'/dx ``A`` (nb, 2n, 2n): z' depends on x through q'' alone."""
        nb, n2 = A.shape[0], A.shape[-1]
        out = np.zeros((nb, width, width))
        out[:, :n2, :n2] = A
        out[:, n2:, :n2] = self.B @ A[:, n2 // 2 :, :]
        out[:, n2:, n2:] = self.A
        return out

    def scalar(self, rhs, jac, n2: int):
        """``(rhs, jac)`` of one member on plain floats augmented with the filters, from
        the model's own (:func:`~motoride.simulation.nonlinear.solve_nonlinear`'s
        functions of floats): the state is ``(x (2n), z (K))``."""
        n = n2 // 2
        n_A, n_B, width = self.A, self.B, n2 + self.size
        # Each filter state's rate on (q'', z): one small product (Python sums of the
        # non-zero terms cost twice as much).
        weights = np.concatenate([self.B, self.A], axis=1)

        def augmented(s, state):
            rates = rhs(s, state[:n2])
            return rates + (weights @ np.array(rates[n:] + state[n2:].tolist())).tolist()

        def augmented_jacobian(s, state):
            J = np.zeros((width, width))
            J[:n2, :n2] = jac(s, state[:n2])
            J[n2:, :n2] = n_B @ J[n:n2, :n2]
            J[n2:, n2:] = n_A
            return J

        return augmented, augmented_jacobian

    def signals(self, z: np.ndarray, qdd: np.ndarray | None = None) -> np.ndarray:
        """The weighted signals, (..., channels), from the filters' states z (..., K) and
        the accelerations q'' (..., n) (None when every D is zero, as for ISO 2631-1's)."""
        out = z @ self.C.T
        return out if qdd is None else out + qdd @ self.D.T
