"""The terms an analytic excitation is made of: switched-on exponential polynomials.

:class:`SwitchedTerm` is one channel's term, ``H(t - tau) Re(sum_p c_p (t - tau)^p
exp(s (t - tau)))``; :class:`InputGroup` the terms of every channel of the input vector
switched on at one time with one rate, merged (:func:`_group`); ``_TermTable`` packs
groups into arrays to evaluate them at many times at once.  What
:class:`~motoride.solve.excitation.AnalyticExcitation` is built of.

Importing this module loads numpy only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motoride.errors import RoadError, check_real

__all__ = ["InputGroup", "SwitchedTerm"]


def _complex(name: str, value: object) -> complex:
    try:
        number = complex(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise RoadError(f"{name} = {value!r} is not allowed: must be a finite number") from None
    if not (math.isfinite(number.real) and math.isfinite(number.imag)):
        raise RoadError(f"{name} = {value!r} is not allowed: must be a finite number")
    return number


@dataclass(frozen=True)
class SwitchedTerm:
    """One switched-on exponential-polynomial signal.

    ``f(t) = H(t - tau) Re(sum_p coeffs[p] (t - tau)^p exp(rate (t - tau)))``

    Parameters
    ----------
    tau : float
        Switch-on time (s).  H(0) = 1: the term acts from ``t = tau`` on.
    rate : complex
        Exponent s (1/s); ``1j * omega`` for a sinusoid of angular frequency
        omega (rad/s), 0 for a polynomial (step, ramp).
    coeffs : tuple of complex
        Polynomial coefficients in ascending powers, ``coeffs[p]`` in m/s^p.
        For a real ``rate`` only their real parts matter.
    """

    tau: float
    rate: complex
    coeffs: tuple[complex, ...]

    def __post_init__(self) -> None:
        tau = check_real("tau", self.tau, "s", RoadError)
        rate = _complex("rate", self.rate)
        coeffs = tuple(_complex(f"coeffs[{p}]", c) for p, c in enumerate(self.coeffs))
        if not coeffs:
            raise RoadError("coeffs = () is not allowed: must hold at least one coefficient")
        if rate.imag == 0.0:
            coeffs = tuple(complex(c.real, 0.0) for c in coeffs)
        object.__setattr__(self, "tau", tau)
        object.__setattr__(self, "rate", rate)
        object.__setattr__(self, "coeffs", coeffs)

    @property
    def degree(self) -> int:
        """Degree of the polynomial factor."""
        return len(self.coeffs) - 1

    @property
    def start_value(self) -> float:
        """Value at the switch-on time, ``f(tau)`` (m)."""
        return self.coeffs[0].real

    def derivative(self) -> SwitchedTerm:
        """The term's derivative for ``t > tau`` (the impulse at ``tau`` is left out).

        ``d/dt [t^p e^{s t}] = (s t^p + p t^(p-1)) e^{s t}``.
        """
        c = self.coeffs
        d = [self.rate * c[p] + (p + 1) * c[p + 1] for p in range(len(c) - 1)]
        d.append(self.rate * c[-1])
        return SwitchedTerm(self.tau, self.rate, tuple(d))

    def rebased(self, new_tau: float) -> SwitchedTerm:
        """The same signal written as switched on at ``new_tau`` (valid for t >= both taus).

        Used to move terms switched on before t = 0 to t = 0:
        ``(t - tau)^p e^{s (t - tau)} = ((t - new_tau) + delta)^p e^{s delta} e^{s (t - new_tau)}``
        with ``delta = new_tau - tau``.
        """
        delta = float(new_tau) - self.tau
        scale = np.exp(self.rate * delta)
        out = [0j] * len(self.coeffs)
        for p, c in enumerate(self.coeffs):
            for q in range(p + 1):
                out[q] += c * scale * math.comb(p, q) * delta ** (p - q)
        return SwitchedTerm(float(new_tau), self.rate, tuple(out))

    def __call__(self, t: ArrayLike) -> NDArray[np.float64]:
        """Value at times ``t`` (s), any shape; same shape out (m)."""
        t = np.asarray(t, dtype=float)
        tt = t - self.tau
        on = tt >= 0.0
        tt = np.where(on, tt, 0.0)
        poly = np.zeros(tt.shape, dtype=complex)
        for c in reversed(self.coeffs):
            poly = poly * tt + c
        return np.where(on, (poly * np.exp(self.rate * tt)).real, 0.0)


@dataclass(frozen=True, eq=False)
class InputGroup:
    """Terms of the input vector U switched on at the same time with the same rate.

    Contribution to U (size P = 2m) for ``t >= tau``:
    ``Re(sum_p coeffs[p] (t - tau)^p exp(rate (t - tau)))``.

    Attributes
    ----------
    tau : float
        Switch-on time (s), >= 0.
    rate : complex
        Exponent s (1/s).
    coeffs : ndarray, shape (degree + 1, P), complex
        Coefficient vectors in ascending powers (read only); columns 0..m-1 are
        the wheel heights u, columns m..2m-1 their rates u'.
    """

    tau: float
    rate: complex
    coeffs: NDArray[np.complex128]

    @property
    def degree(self) -> int:
        """Degree of the polynomial factor."""
        return self.coeffs.shape[0] - 1


class _TermTable:
    """Switched terms of several channels packed into arrays for fast evaluation."""

    def __init__(self, groups: Sequence[InputGroup], width: int):
        self.width = width
        degree = max((g.degree for g in groups), default=0)
        self.tau = np.array([g.tau for g in groups], dtype=float)
        self.rate = np.array([g.rate for g in groups], dtype=complex)
        self.coeffs = np.zeros((len(groups), degree + 1, width), dtype=complex)
        for k, g in enumerate(groups):
            self.coeffs[k, : g.degree + 1] = g.coeffs
        self.powers = np.arange(degree + 1)
        self.flat = self.coeffs.reshape(-1, width)

    def __call__(self, t: ArrayLike, start: float | None = None) -> NDArray[np.float64]:
        """Sum of the terms at times ``t``; with ``start``, of the terms on at ``start`` only."""
        times = np.asarray(t, dtype=float)
        flat_t = times.reshape(-1)
        out = np.zeros((flat_t.size, self.width))
        if self.tau.size == 0:
            return out.reshape(times.shape + (self.width,))
        # Bound the temporaries (times x terms x powers) for long term lists.
        chunk = max(1, 1_000_000 // self.flat.shape[0])
        for lo in range(0, flat_t.size, chunk):
            tt = flat_t[lo : lo + chunk, None] - self.tau[None, :]
            if start is None:
                on = tt >= 0.0
            else:
                on = np.broadcast_to(self.tau <= start, tt.shape)
            tt = np.where(on, tt, 0.0)
            e = np.exp(self.rate * tt) * on
            basis = e[:, :, None] * tt[:, :, None] ** self.powers
            out[lo : lo + chunk] = (basis.reshape(tt.shape[0], -1) @ self.flat).real
        return out.reshape(times.shape + (self.width,))


def _group(channels: Sequence[Sequence[SwitchedTerm]]) -> tuple[InputGroup, ...]:
    """Merge the terms of all channels by (tau, rate) into :class:`InputGroup` s."""
    width = len(channels)
    merged: dict[tuple[float, complex], dict[int, list[complex]]] = {}
    for column, terms in enumerate(channels):
        for term in terms:
            per_column = merged.setdefault((term.tau, term.rate), {})
            acc = per_column.setdefault(column, [])
            for p, c in enumerate(term.coeffs):
                if p < len(acc):
                    acc[p] += c
                else:
                    acc.append(c)
    groups = []
    for (tau, rate), per_column in sorted(merged.items(), key=lambda kv: kv[0][0]):
        degree = max(len(c) for c in per_column.values()) - 1
        coeffs = np.zeros((degree + 1, width), dtype=complex)
        for column, acc in per_column.items():
            coeffs[: len(acc), column] = acc
        # Drop vanishing top powers (e.g. the derivative of a ramp's slope term).
        while coeffs.shape[0] > 1 and not np.any(coeffs[-1]):
            coeffs = coeffs[:-1]
        if not np.any(coeffs):
            continue
        coeffs.setflags(write=False)
        groups.append(InputGroup(tau, rate, coeffs))
    return tuple(groups)
