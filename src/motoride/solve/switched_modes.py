"""One element state of one member, in the closed form the batched switched solver uses.

In an element state a member obeys ``x' = A x + B U(t) + g``.  Between the road's
breakpoints (a profile's knots, the switch times of a sine or bump) the state is

    x(t) = x_p(t) + Re(V a(t)),   a(t) = e^{Lambda (t - t_r)} a(t_r),

with ``A = V diag(Lambda) V^-1`` and
``x_p`` the particular response to the inputs on that smooth piece: for a profile
``H U(t) + x_c``, linear in U = (u, u'); for a sine or bump a sum of the groups'
``Re(sum_p q_p s^p e^{r s})``.  At a breakpoint x is continuous while ``x_p``
jumps, so ``a`` takes a kick ``-V^-1 dx_p``.  Every linear row ``R`` on
``(x, U, 1)`` (an event function, an output) is then ``y_p(t) + Re(R_x V a(t))``:
evaluated anywhere in closed form, with derivatives and a bound on its curvature
(:mod:`motoride.solve.switched`).

A state whose A is defective or ill-conditioned, singular (a body in free flight)
or resonant with the road has no such form: :class:`NotModal`, and the member is
solved by matrix exponentials (:mod:`motoride.solve.events`) instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from motoride.solve.excitation import AnalyticExcitation, PiecewiseLinearExcitation

__all__ = ["AnalyticInputs", "ModalState", "NotModal", "ProfileInputs", "inputs_of"]

ComplexArray = NDArray[np.complex128]
FloatArray = NDArray[np.float64]

COND_LIMIT = 1e8
"""Largest condition number of the eigenvector matrix of a modal state."""
_NULL = 1e-7
"""Eigenvalues below this (relative to the largest) span A's null space (a free flight:
its double zero is split by about the square root of rounding)."""
_RESONANCE = 1e-8
"""A road rate within this (relative) of an eigenvalue is resonant."""


class NotModal(Exception):
    """An element state without the modal closed form (defective, singular, resonant A)."""


# ---------------------------------------------------------------------- inputs


class ProfileInputs:
    """A piecewise-linear road: ``U = (u, u')`` with u linear between knots."""

    kind = "profile"

    def __init__(self, excitation: PiecewiseLinearExcitation, t_end: float):
        self.excitation = excitation
        self.m = excitation.n_wheels
        knots = np.concatenate(excitation.knot_times)
        self.breakpoints = np.unique(knots[(knots > 0.0) & (knots < t_end)])

    def U(self, times: FloatArray) -> FloatArray:  # noqa: N802 - the model's name
        """U at ``times`` (right limits at knots), (L, P)."""
        return self.excitation.U(times)

    def U_left(self, times: FloatArray) -> FloatArray:  # noqa: N802
        """U's left limits at ``times`` (the slope of the piece before), (L, P)."""
        U = self.excitation.U(times)
        m = self.m
        U[:, m:] = self.excitation.du(np.nextafter(times, -np.inf))
        return U

    def dU(self, times: FloatArray) -> FloatArray:  # noqa: N802
        return self.excitation.dU(times)


class AnalyticInputs:
    """A sine or bump road: U a sum of switched exponential-polynomial groups."""

    kind = "analytic"

    def __init__(self, excitation: AnalyticExcitation, t_end: float):
        self.excitation = excitation
        groups = excitation.groups
        self.groups = groups
        self.tau = np.array([g.tau for g in groups], dtype=float)
        self.rate = np.array([g.rate for g in groups], dtype=complex)
        self.degree = max((g.degree for g in groups), default=0)
        self.coeffs = np.zeros((len(groups), self.degree + 1, excitation.n_inputs), dtype=complex)
        for k, g in enumerate(groups):
            self.coeffs[k, : g.degree + 1] = g.coeffs
        taus = self.tau[(self.tau > 0.0) & (self.tau < t_end)]
        self.breakpoints = np.unique(taus)

    def U(self, times: FloatArray) -> FloatArray:  # noqa: N802
        return self.excitation.U(times)

    def U_left(self, times: FloatArray) -> FloatArray:  # noqa: N802
        """U's left limits: U is continuous (its rate too, but for the impulse-free
        convention of the excitation), so U itself."""
        return self.excitation.U(np.nextafter(times, -np.inf))

    def dU(self, times: FloatArray) -> FloatArray:  # noqa: N802
        return self.excitation.dU(times)

    def basis(self, times: FloatArray, order: int = 0, left: bool = False) -> ComplexArray:
        """``d^order/dt^order [t >= tau_g] s^p e^{r_g s}`` with s = t - tau_g: (L, G, D+1).

        ``left``: a group switched on exactly at a time is not on yet there.
        """
        s = times[:, None] - self.tau[None, :]
        on = s > 0.0 if left else s >= 0.0
        s = np.where(on, s, 0.0)
        rate = self.rate[None, :]
        e = np.exp(rate * s)
        e *= on
        if self.degree == 0:  # sines and bumps: r^k e^{r s}
            return (e if order == 0 else e * rate**order)[..., None]
        out = np.zeros(s.shape + (self.degree + 1,), dtype=complex)
        for power in range(self.degree + 1):
            # d^k (s^p e^{r s}) = sum_j C(k, j) [p!/(p-j)!] s^(p-j) r^(k-j) e^{r s}
            total = np.zeros(s.shape, dtype=complex)
            for j in range(min(order, power) + 1):
                falling = math.perm(power, j)
                total = total + math.comb(order, j) * falling * s ** (power - j) * rate ** (
                    order - j
                )
            out[..., power] = total * e
        return out


def inputs_of(excitation, t_end: float):
    """The :class:`ProfileInputs` or :class:`AnalyticInputs` of an excitation."""
    if isinstance(excitation, PiecewiseLinearExcitation):
        return ProfileInputs(excitation, t_end)
    return AnalyticInputs(excitation, t_end)


# ------------------------------------------------------------------ the state


@dataclass
class ModalState:
    """The closed form of one member in one element state (see the module docstring).

    The state space splits into the modes of A's non-zero eigenvalues and, for a body
    in free flight, the generalized null space of A (where ``e^{A s}`` is a polynomial
    in s: the flight's position, velocity and the fall under gravity).

    Attributes
    ----------
    lam : ndarray (n,)
        The non-zero eigenvalues of A (complex pairs both kept: ``Re(V a)`` is real).
    V, Vinv : ndarrays (N, n), (n, N)
        Their eigenvectors, and the rows that take x to its modal amplitudes (zero on
        the null space).
    x_c : ndarray (N,)
        The particular response to the constant ``g`` (its modal part).
    nil, pi0 : ndarrays (N, N) or None
        Free flight: ``A P0`` (nilpotent) and the projector P0 onto the null space.
    g0 : ndarray (N,) or None
        Free flight: ``P0 g``, the constant force along the null space.
    H : ndarray (N, P) or None
        Profiles: the particular response ``H U`` to a linear piece of the road.
    L_v : ndarray (n, m) or None
        Profiles: the kick ``-V^-1 dx_p = L_v du'`` of a change of the road's slope.
    q : ndarray (G, D+1, N) or None
        Sines and bumps: each group's particular response coefficients.
    kicks : ndarray (G, n) or None
        Sines and bumps: the kick of each group's switching on.
    """

    lam: ComplexArray
    V: ComplexArray
    Vinv: ComplexArray
    x_c: FloatArray
    nil: FloatArray | None = None
    pi0: FloatArray | None = None
    g0: FloatArray | None = None
    H: FloatArray | None = None
    L_v: ComplexArray | None = None
    q: ComplexArray | None = None
    kicks: ComplexArray | None = None

    @classmethod
    def of(
        cls, A: FloatArray, B: FloatArray, g: FloatArray, inputs, lead: int | None = None
    ) -> ModalState:
        """The closed form of ``x' = A x + B U + g`` on ``inputs``, or :class:`NotModal`.

        ``lead``: the first ``lead`` states are not driven by the others (a model with
        the filters its outputs drive): their modes are found on their own block, so
        they are the model's own to the last digit, whatever the filters add.
        """
        N = A.shape[0]
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B)) and np.all(np.isfinite(g))):
            raise NotModal("the matrices are not finite")
        lam, V, Z, inverse = _decompose(A, N if lead is None else lead)
        n = lam.size
        Vinv = inverse[:n]
        nil = pi0 = g0 = None
        if Z is not None:
            pi0 = (Z @ inverse[n:]).real
            nil = A @ pi0
            if np.abs(pi0 @ B).max(initial=0.0) > 1e-9 * max(np.abs(B).max(initial=0.0), 1e-300):
                raise NotModal("the road drives a body in free flight")
            g0 = pi0 @ g

        def modal_solve(rate, f):
            """(rate I - A)^-1 f on the modes (f with no part on the null space)."""
            return V @ ((Vinv @ f) / (rate - lam)[:, None])

        x_c = modal_solve(0.0, g[:, None])[:, 0].real
        state = cls(lam, V, Vinv, x_c, nil, pi0, g0)
        if inputs.kind == "profile":
            m = inputs.m
            H_u = modal_solve(0.0, B[:, :m]).real
            H_v = -modal_solve(0.0, H_u - B[:, m:]).real
            state.H = np.concatenate([H_u, H_v], axis=1)
            state.L_v = -(Vinv @ H_v)
        else:
            G, D1, _ = inputs.coeffs.shape
            q = np.zeros((G, D1, N), dtype=complex)
            for j in range(G):
                rate = inputs.rate[j]
                near = np.abs(rate - lam) <= _RESONANCE * (abs(rate) + np.abs(lam))
                if near.any():
                    raise NotModal("the road is resonant with a mode")
                forcing = (inputs.coeffs[j] @ B.T).T  # (N, D+1)
                q[j, D1 - 1] = modal_solve(rate, forcing[:, D1 - 1 :])[:, 0]
                for p in range(D1 - 2, -1, -1):
                    rhs = forcing[:, p] - (p + 1) * q[j, p + 1]
                    q[j, p] = modal_solve(rate, rhs[:, None])[:, 0]
            state.q = q
            state.kicks = -(Vinv @ q[:, 0].real.T).T  # (G, n)
        return state

    def flight(self, x: FloatArray) -> FloatArray | None:
        """Free flight: the null-space part of the state from x at a restart, as
        polynomial coefficients in the time since: (k + 1, N), or None."""
        if self.nil is None:
            return None
        k = max(int(round(np.trace(self.pi0))), 1)
        out = np.zeros((k + 2, x.size))
        z = self.pi0 @ x
        force = self.g0
        factorial = 1.0
        for j in range(k + 2):
            if j > 0:
                factorial *= j
            out[j] = z / factorial
            if j >= 1:
                out[j] += force / factorial
            z = self.nil @ z
            force = self.nil @ force if j >= 1 else force
        return out


def _decompose(A: FloatArray, lead: int):
    """A's non-zero eigenvalues, their eigenvectors V, a basis Z of its generalized null
    space (None if A is regular) and the rows of ``[V Z]^-1``: (n,), (N, n), (N, k),
    (n + k, N).

    With ``lead < N`` the matrix is lower block-triangular (its first ``lead`` states
    not driven by the rest); the leading block is decomposed alone and its modes
    extended to the trailing states, which add their own modes (never zero ones).
    """
    N = A.shape[0]
    if lead < N:
        if np.any(A[:lead, lead:]):
            raise ValueError("the leading states are driven by the trailing ones")
        lam_m, V_m, Z_m, inverse_m = _decompose(A[:lead, :lead], lead)
        A_ff, A_fm = A[lead:, lead:], A[lead:, :lead]
        mu, W_f = np.linalg.eig(A_ff)
        scale = max(float(np.abs(mu).max()), float(np.abs(lam_m).max(initial=0.0)), 1e-300)
        if np.abs(mu).min() <= _NULL * scale or not np.linalg.cond(W_f) <= COND_LIMIT:
            raise NotModal("the trailing states are singular or defective")
        gaps = np.abs(lam_m[:, None] - mu[None, :])
        if gaps.size and gaps.min() <= _RESONANCE * scale:
            raise NotModal("a mode of the leading states drives a trailing one at resonance")
        F = N - lead
        eye = np.eye(F)
        X = (
            np.stack(
                [
                    np.linalg.solve(lam_i * eye - A_ff, A_fm @ V_m[:, i])
                    for i, lam_i in enumerate(lam_m)
                ],
                axis=1,
            )
            if lam_m.size
            else np.zeros((F, 0), dtype=complex)
        )
        V = np.block([[V_m, np.zeros((lead, F))], [X, W_f]])
        lam = np.concatenate([lam_m, mu])
        W_f_inv = np.linalg.inv(W_f)
        lower = X
        Z = None
        if Z_m is not None:
            # The trailing part Y of the invariant null space: A_ff Y - Y J = -A_fm Z_m.
            J = np.linalg.lstsq(Z_m, A[:lead, :lead] @ Z_m, rcond=None)[0]
            Y = scipy.linalg.solve_sylvester(A_ff, -J, -A_fm @ Z_m)
            Z = np.concatenate([Z_m, Y], axis=0)
            lower = np.concatenate([X, Y], axis=1)
        k_m = 0 if Z_m is None else Z_m.shape[1]
        n_m = lam_m.size
        tail = -W_f_inv @ lower @ inverse_m  # (F, lead)
        inverse = np.zeros((n_m + F + k_m, N), dtype=complex)
        inverse[:n_m, :lead] = inverse_m[:n_m]
        inverse[n_m : n_m + F, :lead] = tail
        inverse[n_m : n_m + F, lead:] = W_f_inv
        inverse[n_m + F :, :lead] = inverse_m[n_m:]
        return lam, V, Z, inverse
    lam_all, W = np.linalg.eig(A)
    if not np.all(np.isfinite(lam_all)):
        raise NotModal("eigenvalues are not finite")
    scale = max(float(np.abs(lam_all).max()), 1e-300)
    zero = np.abs(lam_all) <= _NULL * scale
    V = W[:, ~zero]
    lam = lam_all[~zero]
    if not zero.any():
        if not np.linalg.cond(V) <= COND_LIMIT:
            raise NotModal("A is defective or nearly so")
        return lam, V, None, np.linalg.inv(V)
    # The generalized null space: the null space of A^k, k its multiplicity.
    k = int(zero.sum())
    power = np.linalg.matrix_power(A / scale, k)
    _, _, vh = np.linalg.svd(power)
    Z = vh[N - k :].conj().T  # (N, k)
    basis = np.concatenate([V, Z], axis=1)
    if not np.linalg.cond(basis) <= COND_LIMIT:
        raise NotModal("the null space of A is not apart from its modes")
    return lam, V, Z, np.linalg.inv(basis)


@dataclass
class Rows:
    """Linear rows ``R = (R_x, R_U, r_1)`` on ``(x, U, 1)`` in one modal state, for fast
    closed-form evaluation: ``RV = R_x V``, and the particular
    part: a profile's ``G_U U + g0``, or the groups' ``Y`` (G, D+1, r) with U's own."""

    RV: ComplexArray  # (r, n)
    g0: FloatArray  # (r,)
    R_x: FloatArray  # (r, N): the rows on x (for a free flight's polynomial)
    G_U: FloatArray | None = None  # (r, P)
    Y: ComplexArray | None = None  # (G, D+1, r)

    @classmethod
    def of(cls, rows: FloatArray, modal: ModalState, inputs) -> Rows:
        N = modal.V.shape[0]
        R_x, R_U, r_1 = rows[:, :N], rows[:, N:-1], rows[:, -1]
        RV = R_x @ modal.V
        g0 = R_x @ modal.x_c + r_1
        if modal.H is not None:
            return cls(RV, g0, R_x, G_U=R_x @ modal.H + R_U)
        Y = np.einsum("gpn,rn->gpr", modal.q, R_x) + np.einsum("gpi,ri->gpr", inputs.coeffs, R_U)
        return cls(RV, g0, R_x, Y=Y)
