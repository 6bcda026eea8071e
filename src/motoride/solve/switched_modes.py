"""One element state of every member of a chunk, in the closed form the switched solver uses.

In an element state a member obeys ``x' = A x + B U(t) + g``.  Between the road's
breakpoints (a profile's knots, the switch times of a sine or bump) the state is

    x(t) = x_p(t) + Re(V a(t)),   a(t) = e^{Lambda (t - t_r)} a(t_r),

with ``A = V diag(Lambda) V^-1`` and ``x_p`` the particular response to the inputs on
that smooth piece: for a profile ``H U(t) + x_c``, linear in U = (u, u'); for a sine
or bump a sum of the groups' ``Re(sum_p q_p s^p e^{r s})``.  At a breakpoint x is
continuous while ``x_p`` jumps, so ``a`` takes a kick ``-V^-1 dx_p``.  Every linear
row R on ``(x, U, 1)`` (an event function, an output) is then
``y_p(t) + Re(R_x V a(t))``: evaluated anywhere in closed form, with derivatives and a
bound on its curvature (:mod:`motoride.solve.switched_batch`).

:func:`modes_of` finds this form for all members at once (stacked eigen-decompositions).
A member whose A is defective or ill-conditioned, whose flight the road drives, or
that is resonant with the road has none: it is left out (``ok`` False) and solved by
matrix exponentials (:mod:`motoride.solve.events`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from motoride.solve.excitation import AnalyticExcitation, PiecewiseLinearExcitation

__all__ = ["AnalyticInputs", "Modes", "ProfileInputs", "Rows", "inputs_of", "modes_of"]

ComplexArray = NDArray[np.complex128]
FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

COND_LIMIT = 1e8
"""Largest condition number of the eigenvector matrix of a modal state."""
_NULL = 1e-7
"""Eigenvalues below this (relative to the largest) span A's null space (a free flight:
its double zero is split by about the square root of rounding)."""
_RESONANCE = 1e-8
"""A road rate within this (relative) of an eigenvalue is resonant."""


# ---------------------------------------------------------------------- inputs


class ProfileInputs:
    """A piecewise-linear road: ``U = (u, u')`` with u linear between knots."""

    kind = "profile"

    def __init__(self, excitation: PiecewiseLinearExcitation, t_end: float):
        self.excitation = excitation
        self.m = excitation.n_wheels
        knots = np.concatenate(excitation.knot_times)
        self.breakpoints = np.unique(knots[(knots > 0.0) & (knots < t_end)])
        # The change of the road's slope u' at each breakpoint, (K, m): its kick.
        self.jumps = (
            self.U(self.breakpoints)[:, self.m :] - self.U_left(self.breakpoints)[:, self.m :]
        )

    def slope_jumps(self, points: FloatArray) -> FloatArray:
        """The change of u' (L, m) at each of ``points`` (L,), breakpoints or not."""
        at = np.clip(
            np.searchsorted(self.breakpoints, points), 0, max(self.breakpoints.size - 1, 0)
        )
        if self.breakpoints.size and np.array_equal(self.breakpoints[at], points):
            return self.jumps[at]
        return self.U(points)[:, self.m :] - self.U_left(points)[:, self.m :]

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
        # Groups of one rate on the unit circle (a bump's on and off, a sine's parts) sum,
        # once all are on, to e^{r t} sum_g c_g e^{-r tau_g}: bounded together, their
        # cancelling (a bump after its end) is seen.  ``merge`` (G, C) holds e^{-r tau_g}
        # for each such rate's groups; ``single`` the groups bounded one by one.
        constant = np.all(self.coeffs[:, 1:] == 0.0, axis=(1, 2)) & (self.rate.real == 0.0)
        rates = np.unique(self.rate[constant])
        self.merge = np.zeros((len(groups), rates.size), dtype=complex)
        for c, rate in enumerate(rates):
            members = constant & (self.rate == rate)
            self.merge[members, c] = np.exp(-rate * self.tau[members])
        self.merged_rate = rates
        self.single = ~constant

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
class Modes:
    """The closed form of every member of a chunk in one element state (see the module
    docstring), stacked by member (nb) and padded to M modes.

    The state space splits into the modes of A's non-zero eigenvalues and, for a body
    in free flight, the generalized null space of A (where ``e^{A s}`` is a polynomial
    in s: the flight's position, velocity and the fall under gravity).  Of each complex
    pair of modes one is kept, its eigenvector doubled (``Re(V a)`` is real); a member
    with fewer than M modes has its other modes zero (``lam``, V's columns and Vinv's
    rows).

    Attributes
    ----------
    ok : ndarray (nb,) of bool
        The members with this closed form; the others' entries are zero.
    lam : ndarray (nb, M)
        The non-zero eigenvalues kept (the one of each pair with a positive imaginary
        part).
    V, Vinv : ndarrays (nb, N, M), (nb, M, N)
        Their eigenvectors (weighted: doubled for a pair), and the rows taking x to its
        modal amplitudes.
    x_c : ndarray (nb, N)
        The particular response to the constant ``g`` (its modal part).
    nil, pi0 : ndarrays (nb, N, N)
        Free flight: ``A P0`` (nilpotent) and the projector P0 onto the null space
        (zeros for a member without one).
    g0 : ndarray (nb, N)
        Free flight: ``P0 g``, the constant force along the null space.
    nulls : ndarray (nb,) of int
        The null space's dimension.
    H, L_v : ndarrays (nb, N, P), (nb, M, m) or None
        Profiles: the particular response ``H U`` to a linear piece of the road, and
        the kick ``-V^-1 dx_p = L_v du'`` of a change of its slope.
    q, kicks : ndarrays (nb, G, D+1, N), (nb, G, M) or None
        Sines and bumps: each group's particular response coefficients, and the kick of
        its switching on.
    """

    ok: BoolArray
    lam: ComplexArray
    V: ComplexArray
    Vinv: ComplexArray
    x_c: FloatArray
    nil: FloatArray
    pi0: FloatArray
    g0: FloatArray
    nulls: NDArray[np.intp]
    H: FloatArray | None = None
    L_v: ComplexArray | None = None
    q: ComplexArray | None = None
    kicks: ComplexArray | None = None

    def flight(self, idx, x: FloatArray, degree: int) -> FloatArray:
        """Free flight: the null-space part of the states ``x`` (k, N) of members idx at a
        restart, as polynomial coefficients in the time since: (k, degree, N)."""
        k = x.shape[0]
        out = np.zeros((k, degree, x.shape[1]))
        nulls = self.nulls[idx]
        if not nulls.any():
            return out
        pi0, nil, g0 = self.pi0[idx], self.nil[idx], self.g0[idx]
        z = np.einsum("kij,kj->ki", pi0, x)
        force = g0
        factorial = 1.0
        for j in range(min(int(nulls.max()) + 2, degree)):
            if j > 0:
                factorial *= j
            out[:, j] = z / factorial
            if j >= 1:
                out[:, j] += force / factorial
                force = np.einsum("kij,kj->ki", nil, force)
            z = np.einsum("kij,kj->ki", nil, z)
        return out


def modes_of(A: FloatArray, B: FloatArray, g: FloatArray, inputs, lead: int | None) -> Modes:
    """The closed form of ``x' = A x + B U + g`` (A (nb, N, N), B (nb, N, P), g (nb, N))
    on ``inputs`` for every member.

    ``lead``: the first ``lead`` states are not driven by the others (a model with the
    filters its outputs drive): their modes are found on their own block, so they are
    the model's own to the last digit, whatever the filters add.
    """
    nb, N, _ = A.shape
    ok = np.all(np.isfinite(A), axis=(1, 2)) & np.all(np.isfinite(B), axis=(1, 2))
    ok &= np.all(np.isfinite(g), axis=1)
    lam = np.zeros((nb, N), dtype=complex)
    V = np.zeros((nb, N, N), dtype=complex)
    Vinv = np.zeros((nb, N, N), dtype=complex)
    Z = np.zeros((nb, N, N), dtype=complex)
    Zinv = np.zeros((nb, N, N), dtype=complex)
    nulls = np.zeros(nb, dtype=np.intp)
    safe = np.where(ok[:, None, None], A, 0.0)
    _decompose(safe, N if lead is None else lead, ok, lam, V, Vinv, Z, Zinv, nulls)
    pi0 = np.einsum("bik,bkj->bij", Z, Zinv).real
    nil = A @ pi0
    g0 = np.einsum("bij,bj->bi", pi0, g)
    drive = np.abs(pi0 @ B).max(axis=(1, 2), initial=0.0)
    ok &= drive <= 1e-9 * np.maximum(np.abs(B).max(axis=(1, 2), initial=0.0), 1e-300)
    live = lam != 0.0

    def modal_solve(rate, f):
        """(rate I - A)^-1 f on the modes (f (nb, N, c) with no part on the null space)."""
        gap = np.where(live, rate - lam, 1.0)[..., None]
        return V @ ((Vinv @ f) / gap)

    x_c = modal_solve(0.0, g[..., None])[..., 0].real
    modes = Modes(ok, lam, V, Vinv, x_c, nil, pi0, g0, nulls)
    if inputs.kind == "profile":
        m = inputs.m
        H_u = modal_solve(0.0, B[:, :, :m]).real
        H_v = -modal_solve(0.0, H_u - B[:, :, m:]).real
        modes.H = np.concatenate([H_u, H_v], axis=2)
        modes.L_v = -(Vinv @ H_v)
    else:
        G, D1, _ = inputs.coeffs.shape
        q = np.zeros((nb, G, D1, N), dtype=complex)
        for j in range(G):
            rate = inputs.rate[j]
            near = np.abs(rate - lam) <= _RESONANCE * (abs(rate) + np.abs(lam))
            ok &= ~np.any(near & live, axis=1)
            forcing = np.einsum("pi,bni->bnp", inputs.coeffs[j], B)  # (nb, N, D+1)
            q[:, j, D1 - 1] = modal_solve(rate, forcing[:, :, D1 - 1 :])[..., 0]
            for p in range(D1 - 2, -1, -1):
                rhs = forcing[:, :, p] - (p + 1) * q[:, j, p + 1]
                q[:, j, p] = modal_solve(rate, rhs[..., None])[..., 0]
        modes.q = q
        modes.kicks = -np.einsum("bmn,bgn->bgm", Vinv, q[:, :, 0].real)
    _zero_out(modes)
    _halve(modes)
    return modes


def _halve(modes: Modes) -> None:
    """One mode of each complex pair, its eigenvector doubled: a real state's amplitudes
    of a pair are conjugate, so ``Re(V a)`` is the kept one's ``2 Re(V_i a_i)``.  The
    modes kept come first, padded to the most any member keeps."""
    lam = modes.lam
    live = lam != 0.0
    upper, lower = live & (lam.imag > 0.0), live & (lam.imag < 0.0)
    modes.ok &= upper.sum(axis=1) == lower.sum(axis=1)
    keep = live & (lam.imag >= 0.0)
    width = max(int(keep.sum(axis=1).max(initial=0)), 1)
    order = np.argsort(~keep, axis=1, kind="stable")[:, :width]
    taken = np.take_along_axis(keep, order, axis=1)  # (nb, width): a mode, not padding
    weight = np.where(np.take_along_axis(upper, order, axis=1), 2.0, 1.0) * taken
    modes.lam = np.take_along_axis(lam, order, axis=1) * taken
    modes.V = np.take_along_axis(modes.V, order[:, None, :], axis=2) * weight[:, None, :]
    modes.Vinv = np.take_along_axis(modes.Vinv, order[:, :, None], axis=1) * taken[..., None]
    if modes.L_v is not None:
        modes.L_v = np.take_along_axis(modes.L_v, order[:, :, None], axis=1) * taken[..., None]
    if modes.kicks is not None:
        modes.kicks = np.take_along_axis(modes.kicks, order[:, None, :], axis=2)
        modes.kicks *= taken[:, None, :]


def _zero_out(modes: Modes) -> None:
    """The entries of members without the closed form: zero (never NaN)."""
    bad = ~modes.ok
    if not bad.any():
        return
    for name in ("lam", "V", "Vinv", "x_c", "nil", "pi0", "g0", "H", "L_v", "q", "kicks"):
        value = getattr(modes, name)
        if value is not None:
            value[bad] = 0.0
    modes.nulls[bad] = 0


def _decompose(A, lead, ok, lam, V, Vinv, Z, Zinv, nulls) -> None:
    """Fill the members' non-zero eigenvalues ``lam``, eigenvectors V and the rows Vinv
    taking x to their amplitudes, and a basis Z of the generalized null space with its
    rows Zinv (all padded with zeros; shapes as :func:`modes_of`'s); clear ``ok`` where
    A has no such form.

    With ``lead < N`` the matrix is lower block-triangular (its first ``lead`` states
    not driven by the rest): the leading block is decomposed alone and its modes
    extended to the trailing states, which add their own modes (never zero ones).
    """
    nb, N, _ = A.shape
    if lead < N:
        if np.any(A[:, :lead, lead:]):
            raise ValueError("the leading states are driven by the trailing ones")
        F = N - lead
        lam_m = np.zeros((nb, lead), dtype=complex)
        V_m = np.zeros((nb, lead, lead), dtype=complex)
        Vinv_m = np.zeros((nb, lead, lead), dtype=complex)
        Z_m = np.zeros((nb, lead, lead), dtype=complex)
        Zinv_m = np.zeros((nb, lead, lead), dtype=complex)
        _decompose(A[:, :lead, :lead], lead, ok, lam_m, V_m, Vinv_m, Z_m, Zinv_m, nulls)
        A_ff, A_fm = A[:, lead:, lead:], A[:, lead:, :lead]
        mu, W_f = np.linalg.eig(A_ff)
        scale = np.maximum(np.abs(mu).max(axis=1), np.abs(lam_m).max(axis=1))
        scale = np.maximum(scale, 1e-300)
        ok &= np.abs(mu).min(axis=1) > _NULL * scale
        ok &= np.linalg.cond(W_f) <= COND_LIMIT
        live = lam_m != 0.0
        gaps = np.abs(lam_m[:, :, None] - mu[:, None, :])
        ok &= ~np.any((gaps <= _RESONANCE * scale[:, None, None]) & live[..., None], axis=(1, 2))
        W_f = np.where(ok[:, None, None], W_f, np.eye(F))
        W_f_inv = np.linalg.inv(W_f)
        # The trailing part of each leading mode: (lam_i I - A_ff) X_i = A_fm V_i.
        eye = np.eye(F)
        shifted = np.where(live, lam_m, 1.0)[:, :, None, None] * eye - A_ff[:, None]
        shifted = np.where(ok[:, None, None, None], shifted, eye)
        rhs = np.einsum("bfm,bmi->bif", A_fm, V_m)  # (nb, lead, F)
        X = np.linalg.solve(shifted, rhs[..., None])[..., 0]  # (nb, lead, F)
        X = np.where(live[..., None], X, 0.0).transpose(0, 2, 1)  # (nb, F, lead)
        lam[:, :lead], lam[:, lead:] = lam_m, np.where(ok[:, None], mu, 0.0)
        V[:, :lead, :lead] = V_m
        V[:, lead:, :lead] = X
        V[:, lead:, lead:] = W_f
        # [[V_m, 0], [X, W_f]]^-1 = [[V_m^-1, 0], [-W_f^-1 X V_m^-1, W_f^-1]] (on the modes)
        Vinv[:, :lead, :lead] = Vinv_m
        Vinv[:, lead:, :lead] = -W_f_inv @ X @ Vinv_m
        Vinv[:, lead:, lead:] = W_f_inv
        if nulls.any():
            # The trailing part Y of the null space: A_ff Y - Y J = -A_fm Z_m, J = Zinv A Z.
            J = Zinv_m @ A[:, :lead, :lead] @ Z_m
            Y = _sylvester(A_ff, J, -(A_fm @ Z_m))
            Z[:, :lead, :lead] = Z_m
            Z[:, lead:, :lead] = Y
            Zinv[:, :lead, :lead] = Zinv_m
            Zinv[:, lead:, :lead] = 0.0
            # The null rows of the whole basis: those of the leading block (its modes'
            # trailing rows take the null part's trailing states off).
            Vinv[:, lead:, :lead] -= W_f_inv @ Y @ Zinv_m
        V[~ok], Vinv[~ok], lam[~ok] = 0.0, 0.0, 0.0
        return
    lam_all, W = np.linalg.eig(A)
    ok &= np.all(np.isfinite(lam_all), axis=1)
    scale = np.maximum(np.abs(lam_all).max(axis=1), 1e-300)
    zero = np.abs(lam_all) <= _NULL * scale[:, None]
    counts = zero.sum(axis=1)
    for k in np.unique(counts[ok]).tolist():
        group = np.flatnonzero(ok & (counts == k))
        order = np.argsort(zero[group], axis=1, kind="stable")  # the modes first
        lam_g = np.take_along_axis(lam_all[group], order, axis=1)
        W_g = np.take_along_axis(W[group], order[:, None, :], axis=2)
        n = N - k
        basis = W_g.copy()
        if k:
            power = np.linalg.matrix_power(A[group] / scale[group, None, None], k)
            _, _, vh = np.linalg.svd(power)
            basis[:, :, n:] = vh[:, n:].conj().transpose(0, 2, 1)
        good = np.linalg.cond(basis) <= COND_LIMIT
        ok[group[~good]] = False
        group, lam_g, basis = group[good], lam_g[good], basis[good]
        if not group.size:
            continue
        inverse = np.linalg.inv(basis)
        lam[group, :n] = lam_g[:, :n]
        V[group, :, :n] = basis[:, :, :n]
        Vinv[group, :n] = inverse[:, :n]
        if k:
            Z[group, :, :k] = basis[:, :, n:]
            Zinv[group, :k] = inverse[:, n:]
            nulls[group] = k


def _sylvester(A: ComplexArray, J: ComplexArray, Q: ComplexArray) -> ComplexArray:
    """Y (nb, F, k) with ``A Y - Y J = Q`` for stacks A (nb, F, F), J (nb, k, k): one
    linear system of size F k per member, ``(I (x) A - J^T (x) I) vec(Y) = vec(Q)``."""
    nb, F, _ = A.shape
    k = J.shape[1]
    eye_k, eye_f = np.eye(k), np.eye(F)
    # vec stacks Y's columns: index (column j, row f) -> j F + f.
    big = np.einsum("ij,bfh->bifjh", eye_k, A) - np.einsum("bji,fh->bifjh", J, eye_f)
    big = big.reshape(nb, k * F, k * F)
    vec = Q.transpose(0, 2, 1).reshape(nb, k * F)
    solved = np.linalg.solve(big, vec[..., None])[..., 0]
    return solved.reshape(nb, k, F).transpose(0, 2, 1)


@dataclass
class Rows:
    """Linear rows ``R = (R_x, R_U, r_1)`` on ``(x, U, 1)`` of every member in one modal
    state, for fast closed-form evaluation: ``RV = R_x V``, and the particular part: a
    profile's ``G_U U + g0``, or the groups' ``Y`` (nb, G, D+1, r) with U's own."""

    RV: ComplexArray  # (nb, r, N)
    g0: FloatArray  # (nb, r)
    R_x: FloatArray  # (nb, r, N): the rows on x (for a free flight's polynomial)
    G_U: FloatArray | None = None  # (nb, r, P)
    Y: ComplexArray | None = None  # (nb, G, D+1, r)

    @classmethod
    def of(cls, rows: FloatArray, modes: Modes, inputs) -> Rows:
        """The rows (nb, r, N + P + 1) in the closed form ``modes``."""
        N = modes.V.shape[1]
        R_x, R_U, r_1 = rows[:, :, :N], rows[:, :, N:-1], rows[:, :, -1]
        RV = R_x @ modes.V
        g0 = np.einsum("brn,bn->br", R_x, modes.x_c) + r_1
        if modes.H is not None:
            return cls(RV, g0, R_x, G_U=R_x @ modes.H + R_U)
        Y = np.einsum("bgpn,brn->bgpr", modes.q, R_x)
        Y = Y + np.einsum("gpi,bri->bgpr", inputs.coeffs, R_U)
        return cls(RV, g0, R_x, Y=Y)
