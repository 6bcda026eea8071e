"""What the solver integrates: road inputs as exact functions of time.

A road (:mod:`motoride.roads`) turns into an *excitation*, an exact
description of the wheel inputs ``u_j(t)`` and their rates ``u_j'(t)`` for
``t >= 0`` that :mod:`motoride.solve` integrates exactly.  There are two kinds:

:class:`AnalyticExcitation`
    Sums of switched-on complex exponentials times polynomials,
    ``u_j(t) = sum_k H(t - tau_k) Re(sum_p c_kp (t - tau_k)^p exp(s_k (t - tau_k)))``
    with H the unit step (H(0) = 1).  ``s = i omega`` gives sinusoids, ``s = 0``
    steps and ramps.  Used by :class:`~motoride.roads.Sine` and
    :class:`~motoride.roads.Bump`.
:class:`PiecewiseLinearExcitation`
    One piecewise-linear time signal per wheel.  Used by
    :class:`~motoride.roads.Profile`.

The input vector of the state-space model is ``U = (u_1..u_m, u_1'..u_m')``
(size P = 2m).  Inputs are continuous for t > 0, so ``u'`` never contains a
Dirac impulse; terms switched on at the same time are grouped so that their
jumps cancel.  At t = 0 the input may start at a non-zero value: integration
starts at t = 0 with the input already applied (no impulse at t = 0).

Importing this module loads numpy only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motoride.errors import RoadError, check_increasing, check_vector
from motoride.solve.terms import InputGroup, SwitchedTerm, _group, _TermTable

__all__ = [
    "AnalyticExcitation",
    "Excitation",
    "InputGroup",
    "PiecewiseLinearExcitation",
    "SwitchedTerm",
]

_JUMP_RTOL = 1e-9
"""Largest jump of an input at a switch time t > 0, relative to the jumping terms."""


@dataclass(frozen=True, eq=False)
class AnalyticExcitation:
    """Wheel inputs that are sums of switched-on exponential-polynomial terms.

    Parameters
    ----------
    terms : sequence of sequence of SwitchedTerm
        ``terms[j]`` are the terms whose sum is ``u_j(t)`` (m) of wheel j.
        Terms switched on before t = 0 are rewritten as switched on at t = 0
        (:meth:`SwitchedTerm.rebased`): only t >= 0 is simulated.  At any
        switch time t > 0 the input of each wheel must be continuous (the jumps
        of the terms switched on there must cancel), else ``u'`` would contain
        an impulse: :class:`RoadError`.

    Attributes
    ----------
    terms : tuple of tuple of SwitchedTerm
        The terms after rebasing, all with ``tau >= 0``.
    groups : tuple of InputGroup
        The terms of U = (u, u') merged by switch time and rate, sorted by
        switch time: what the solver integrates.
    """

    terms: tuple[tuple[SwitchedTerm, ...], ...]
    groups: tuple[InputGroup, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        wheels = []
        for j, wheel in enumerate(self.terms):
            rebased = []
            for term in wheel:
                if not isinstance(term, SwitchedTerm):
                    raise RoadError(
                        f"terms[{j}] holds {term!r} which is not allowed: must be SwitchedTerm"
                    )
                rebased.append(term.rebased(0.0) if term.tau < 0.0 else term)
            wheels.append(tuple(rebased))
            _check_continuous(j, rebased)
        if not wheels:
            raise RoadError("terms = () is not allowed: must hold the terms of at least one wheel")
        object.__setattr__(self, "terms", tuple(wheels))
        channels = list(self.terms) + [tuple(t.derivative() for t in w) for w in self.terms]
        groups = _group(channels)
        object.__setattr__(self, "groups", groups)
        object.__setattr__(self, "_table", _TermTable(groups, 2 * len(wheels)))

    def _derived_table(self, order: int) -> _TermTable:
        """The table of ``d^order U / dt^order`` (made when first asked: peaks need it)."""
        name = f"_table_{order}"
        if name not in self.__dict__:

            def derived(term: SwitchedTerm, times: int) -> SwitchedTerm:
                for _ in range(times):
                    term = term.derivative()
                return term

            channels = [tuple(derived(t, order) for t in w) for w in self.terms]
            channels += [tuple(derived(t, order + 1) for t in w) for w in self.terms]
            object.__setattr__(self, name, _TermTable(_group(channels), 2 * len(self.terms)))
        return self.__dict__[name]

    @property
    def n_wheels(self) -> int:
        """Number of wheel inputs m."""
        return len(self.terms)

    @property
    def n_inputs(self) -> int:
        """Size P = 2m of U = (u, u')."""
        return 2 * len(self.terms)

    @property
    def switch_times(self) -> NDArray[np.float64]:
        """Sorted distinct switch times > 0 (s): where U is not smooth."""
        return np.unique([g.tau for g in self.groups if g.tau > 0.0])

    def U(self, t: ArrayLike) -> NDArray[np.float64]:  # noqa: N802 - U as in the model
        """Input vector ``U = (u, u')`` at times ``t`` (s).

        Parameters
        ----------
        t : array_like, shape (T,) or any shape S
            Times (s), >= 0.

        Returns
        -------
        ndarray, shape S + (2m,)
            Heights u (m) then rates u' (m/s); at a switch time the rate is the
            right limit.
        """
        return self._table(t)  # type: ignore[attr-defined]

    def dU(self, t: ArrayLike) -> NDArray[np.float64]:  # noqa: N802
        """Time derivative ``(u', u'')`` of U at times ``t`` (s); shape S + (2m,) (m/s, m/s^2)."""
        return self._derived_table(1)(t)

    def forcing(self, B: ArrayLike):  # noqa: N803 - the model's name
        """``f(t) = B @ U(t)`` for one time t (s) at a time, as fast as Python allows.

        For integrators that ask for one time per call (``solve_ivp``, ode45):
        the terms are folded into B once, so a call costs a few complex
        exponentials.  B has shape (N, 2m); f returns shape (N,).
        """
        import cmath

        B = np.asarray(B, dtype=float)
        folded = [
            (g.tau, g.rate, np.ascontiguousarray((B @ g.coeffs.T).T), g.degree)
            for g in self.groups
        ]  # each (degree + 1, N), complex
        size = B.shape[0]

        def f(t: float) -> NDArray[np.float64]:
            total = np.zeros(size, dtype=complex)
            for tau, rate, rows, degree in folded:
                if t < tau:
                    continue
                sigma = t - tau
                e = cmath.exp(rate * sigma)
                if degree == 0:
                    total += rows[0] * e
                else:
                    power = e
                    for row in rows:
                        total += row * power
                        power *= sigma
            return total.real

        return f

    def d2U(self, t: ArrayLike) -> NDArray[np.float64]:  # noqa: N802
        """Second time derivative of U at times ``t`` (s); shape S + (2m,)."""
        return self._derived_table(2)(t)

    def U_piece(self, t: ArrayLike, start: float) -> NDArray[np.float64]:  # noqa: N802
        """U of the smooth piece that begins at ``start`` (s), continued to times ``t``.

        Only the terms switched on at or before ``start`` count, whatever t is:
        between two switch times this is U, and at the right end of the piece
        it is U's left limit.  Used by integrators that work piece by piece.
        Shape S + (2m,).
        """
        return self._table(t, float(start))  # type: ignore[attr-defined]

    def piece_function(self, start: float):
        """:meth:`U_piece` of the piece that begins at ``start`` as a function of one time
        on plain floats, for integrators of one design: ``t -> [U_0, ..., U_2m-1]``.

        The terms on at ``start`` are rebased to it (:meth:`SwitchedTerm.rebased`) and
        those with one rate merged, so a call costs one complex exponential per rate.
        """
        import cmath

        start = float(start)
        merged: dict[complex, list[np.ndarray]] = {}
        for g in self.groups:
            if g.tau > start:
                continue
            delta = start - g.tau
            scale = np.exp(g.rate * delta)
            out = np.zeros_like(g.coeffs)
            for p in range(g.coeffs.shape[0]):
                for q in range(p + 1):
                    out[q] += g.coeffs[p] * scale * math.comb(p, q) * delta ** (p - q)
            merged.setdefault(g.rate, []).append(out)
        for rate, parts in merged.items():
            total = np.zeros((max(part.shape[0] for part in parts), self.n_inputs), dtype=complex)
            for part in parts:
                total[: part.shape[0]] += part
            merged[rate] = total
        width = self.n_inputs
        if len(merged) == 1 and all(rows.shape[0] == 1 for rows in merged.values()):
            # One rate, constant coefficients (a sinusoid): U = Re(c exp(s sigma)).
            ((rate, rows),) = merged.items()
            constants = rows[0].tolist()

            def sinusoid(t: float) -> list[float]:
                e = cmath.exp(rate * (t - start))
                return [(c * e).real for c in constants]

            return sinusoid
        # Per rate, each channel's nonzero polynomial, highest power first (Horner).
        terms = [
            (rate, [(j, rows[::-1, j].tolist()) for j in range(width) if np.any(rows[:, j])])
            for rate, rows in merged.items()
        ]

        def U(t: float) -> list[float]:  # noqa: N802
            sigma = t - start
            out = [0.0] * width
            for rate, columns in terms:
                e = cmath.exp(rate * sigma)
                for j, coeffs in columns:
                    value = coeffs[0]
                    for c in coeffs[1:]:
                        value = value * sigma + c
                    out[j] += (value * e).real
            return out

        return U

    def u(self, t: ArrayLike) -> NDArray[np.float64]:
        """Wheel heights u (m) at times ``t`` (s); shape S + (m,)."""
        return self.U(t)[..., : self.n_wheels]

    def du(self, t: ArrayLike) -> NDArray[np.float64]:
        """Wheel height rates u' (m/s) at times ``t`` (s); shape S + (m,)."""
        return self.U(t)[..., self.n_wheels :]


def _check_continuous(wheel: int, terms: Sequence[SwitchedTerm]) -> None:
    jumps: dict[float, list[float]] = {}
    for term in terms:
        if term.tau > 0.0:
            jumps.setdefault(term.tau, []).append(term.start_value)
    for tau, values in jumps.items():
        total = math.fsum(values)
        if abs(total) > _JUMP_RTOL * sum(abs(v) for v in values):
            raise RoadError(
                f"input of wheel {wheel} jumps by {total!r} m at t = {tau!r} s which is not "
                "allowed: inputs must be continuous for t > 0"
            )


# ----------------------------------------------------------- piecewise-linear inputs


@dataclass(frozen=True, eq=False)
class PiecewiseLinearExcitation:
    """Wheel inputs that are piecewise-linear functions of time.

    Wheel j's height is the linear interpolant of ``(knot_times[j], knot_values[j])``;
    before the first knot and after the last it is held at the end values
    (rate 0 there).

    Parameters
    ----------
    knot_times : sequence of array_like, each shape (K_j,)
        Strictly increasing knot times (s) of each wheel (any sign).
    knot_values : sequence of array_like, each shape (K_j,)
        Heights (m) at the knots.
    """

    knot_times: tuple[NDArray[np.float64], ...]
    knot_values: tuple[NDArray[np.float64], ...]

    def __post_init__(self) -> None:
        if len(self.knot_times) != len(self.knot_values):
            raise RoadError(
                f"knot_values has {len(self.knot_values)} wheels which is not allowed: "
                f"knot_times has {len(self.knot_times)}"
            )
        if not self.knot_times:
            raise RoadError("knot_times = () is not allowed: must hold at least one wheel")
        times, values, slopes = [], [], []
        for j, (tk, vk) in enumerate(zip(self.knot_times, self.knot_values, strict=True)):
            tj = check_vector(f"knot_times[{j}]", tk, "s", RoadError)
            vj = check_vector(f"knot_values[{j}]", vk, "m", RoadError)
            if tj.shape != vj.shape:
                raise RoadError(
                    f"knot_values[{j}] has shape {vj.shape} which is not allowed: must match "
                    f"knot_times[{j}] of shape {tj.shape}"
                )
            check_increasing(f"knot_times[{j}]", tj, "s", RoadError)
            times.append(tj)
            values.append(vj)
            # The slope right of each knot, 0 before the first and after the last.
            slope = np.concatenate([[0.0], np.diff(vj) / np.diff(tj), [0.0]])
            slope.setflags(write=False)
            slopes.append(slope)
        object.__setattr__(self, "knot_times", tuple(times))
        object.__setattr__(self, "knot_values", tuple(values))
        object.__setattr__(self, "_slopes", tuple(slopes))

    @property
    def n_wheels(self) -> int:
        """Number of wheel inputs m."""
        return len(self.knot_times)

    @property
    def n_inputs(self) -> int:
        """Size P = 2m of U = (u, u')."""
        return 2 * len(self.knot_times)

    @property
    def switch_times(self) -> NDArray[np.float64]:
        """Sorted distinct knot times > 0 (s): where u' jumps."""
        knots = np.concatenate(self.knot_times)
        return np.unique(knots[knots > 0.0])

    def u(self, t: ArrayLike) -> NDArray[np.float64]:
        """Wheel heights u (m) at times ``t`` (s), any shape S; shape S + (m,)."""
        times = np.asarray(t, dtype=float)
        return np.stack(
            [
                np.interp(times, tk, vk)
                for tk, vk in zip(self.knot_times, self.knot_values, strict=True)
            ],
            axis=-1,
        )

    def du(self, t: ArrayLike) -> NDArray[np.float64]:
        """Rates u' (m/s) at times ``t`` (s): the slope of the piece right of t; shape S + (m,)."""
        times = np.asarray(t, dtype=float)
        out = []
        for tk, slope in zip(self.knot_times, self._slopes, strict=True):  # type: ignore[attr-defined]
            out.append(slope[np.searchsorted(tk, times, side="right")])
        return np.stack(out, axis=-1)

    def U(self, t: ArrayLike) -> NDArray[np.float64]:  # noqa: N802
        """Input vector ``U = (u, u')`` at times ``t`` (s); shape S + (2m,)."""
        return np.concatenate([self.u(t), self.du(t)], axis=-1)

    def dU(self, t: ArrayLike) -> NDArray[np.float64]:  # noqa: N802
        """``(u', u'')`` at times ``t``: u'' is 0 between knots (impulses at knots left out)."""
        rates = self.du(t)
        return np.concatenate([rates, np.zeros_like(rates)], axis=-1)

    def d2U(self, t: ArrayLike) -> NDArray[np.float64]:  # noqa: N802
        """Second time derivative of U at times ``t``: zero between knots."""
        return np.zeros(np.shape(t) + (self.n_inputs,))

    def U_piece(self, t: ArrayLike, start: float) -> NDArray[np.float64]:  # noqa: N802
        """U of the linear piece that begins at ``start`` (s), continued to times ``t``.

        Between two knots this is U; at the right end of the piece it is U's
        left limit.  Used by integrators that work piece by piece.  Shape S + (2m,).
        """
        times = np.asarray(t, dtype=float)
        start = float(start)
        values = self.u(start)
        rates = self.du(start)
        u = values + rates * (times[..., None] - start)
        return np.concatenate([u, np.broadcast_to(rates, u.shape)], axis=-1)

    def piece_function(self, start: float):
        """:meth:`U_piece` of the piece that begins at ``start`` as a function of one time
        on plain floats: ``t -> [U_0, ..., U_2m-1]``."""
        start = float(start)
        values = self.u(start).tolist()
        rates = self.du(start).tolist()

        def U(t: float) -> list[float]:  # noqa: N802
            sigma = t - start
            return [v + r * sigma for v, r in zip(values, rates, strict=True)] + rates

        return U

    def to_analytic(self) -> AnalyticExcitation:
        """The same inputs as switched ramps (exact, one term per knot and wheel).

        ``u_j(t) = v_0 + sum_i (slope_i - slope_{i-1}) H(t - t_i) (t - t_i)`` with
        slope 0 before the first and after the last knot.
        """
        wheels = []
        for tk, vk, slope in zip(
            self.knot_times,
            self.knot_values,
            self._slopes,  # type: ignore[attr-defined]
            strict=True,
        ):
            terms = [SwitchedTerm(0.0, 0.0, (float(vk[0]),))]
            change = np.diff(slope)  # slope is padded with the 0 before and after
            for tau, dslope in zip(tk, change, strict=True):
                if dslope != 0.0:
                    terms.append(SwitchedTerm(float(tau), 0.0, (0.0, float(dslope))))
            wheels.append(tuple(terms))
        return AnalyticExcitation(tuple(wheels))


Excitation = AnalyticExcitation | PiecewiseLinearExcitation
"""What :func:`motoride.solve.solve` integrates."""
