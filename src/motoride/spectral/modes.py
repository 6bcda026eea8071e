"""Modes of a model: natural frequencies, damping ratios, mode shapes, names.

:func:`undamped_modes` solves ``K phi = omega^2 M phi``; :func:`damped_modes`
takes the eigenvalues ``lambda`` of the state matrix A: natural frequency
``|lambda| / 2 pi``, damped frequency ``|Im lambda| / 2 pi``, damping ratio
``-Re lambda / |lambda|`` and the complex mode shape.  An oscillatory mode is a
complex-conjugate pair of eigenvalues and is listed once (by the eigenvalue
with ``Im lambda > 0``).  Real eigenvalues (overdamped motions, such as the
motorcycle's seat between its two springs) are kept and flagged.  Each mode is
named by the coordinate holding most of its kinetic energy, with the names the
model file gives (``model.mode_names``).

Everything is vectorised over the model's batch shape ``...``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from motoride.errors import SpectralError
from motoride.models.linear import LinearModel
from motoride.threads import blas_limited

__all__ = ["DampedModes", "UndampedModes", "damped_modes", "mode_summary", "undamped_modes"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

_REAL_RTOL = 1e-10
"""An eigenvalue counts as real when ``|Im lambda| <= _REAL_RTOL |lambda|``."""


def _energy(phi: ComplexArray, M: FloatArray) -> FloatArray:
    """Kinetic-energy share of each coordinate in each mode, rows sum to 1.

    ``phi`` has shape (..., modes, n); the share of coordinate i in mode k is
    ``Re(conj(phi_ki) (M phi_k)_i) / (phi_k^H M phi_k)``.
    """
    m_phi = np.einsum("...ij,...kj->...ki", M, phi)
    parts = np.real(np.conj(phi) * m_phi)
    total = parts.sum(axis=-1, keepdims=True)
    return parts / np.where(total > 0.0, total, 1.0)


def _normalise(phi: ComplexArray, dominant: NDArray[np.intp]) -> ComplexArray:
    """Shapes scaled so the dominant coordinate's entry is exactly 1."""
    pivot = np.take_along_axis(phi, dominant[..., None], axis=-1)
    return phi / pivot


def _names(
    coordinates: Sequence[str], mode_names: Mapping[str, str], dominant: NDArray[np.intp]
) -> NDArray[np.str_]:
    table = np.array([mode_names.get(q, q) for q in coordinates])
    return table[dominant]


def _single(model: LinearModel, what: str) -> None:
    if model.shape:
        raise SpectralError(
            f"{what} takes one parameter set, not a batch of shape {model.shape}: "
            "index the parameters or loop over them"
        )


@dataclass(frozen=True, eq=False)
class UndampedModes:
    """Undamped natural frequencies and mode shapes, ``K phi = omega^2 M phi``.

    Attributes
    ----------
    coordinates : tuple of str
        The model's coordinates, the order of the last axis of ``shapes``.
    frequency_hz : ndarray, shape (..., n)
        Natural frequencies ``omega / 2 pi``, Hz, ascending.
    shapes : ndarray, shape (..., n, n)
        ``shapes[..., k, :]`` is mode k over the coordinates (m, rad), scaled
        so that its dominant coordinate's entry is 1.
    energy : ndarray, shape (..., n, n)
        Kinetic-energy share of each coordinate in each mode (rows sum to 1).
    names : ndarray of str, shape (..., n)
        Each mode's name by its dominant coordinate.
    """

    coordinates: tuple[str, ...]
    frequency_hz: FloatArray
    shapes: FloatArray
    energy: FloatArray
    names: NDArray[np.str_]


@blas_limited
def undamped_modes(model: LinearModel) -> UndampedModes:
    """Natural frequencies and mode shapes of the undamped model (M, K).

    The symmetric-definite problem ``K phi = omega^2 M phi`` is reduced with
    the Cholesky factor ``M = L L^T`` to the symmetric ``L^-1 K L^-T`` and
    solved for every member of the batch at once.

    Parameters
    ----------
    model : LinearModel
        Any batch shape ``...``.

    Returns
    -------
    UndampedModes
        Frequencies of shape (..., n), shapes of shape (..., n, n).

    Examples
    --------
    >>> import motoride
    >>> from motoride.spectral.modes import undamped_modes
    >>> modes = undamped_modes(motoride.model("quarter_car"))
    >>> [str(name) for name in modes.names]
    ['bounce', 'wheel hop']
    """
    M = np.asarray(model.M, dtype=float)
    K = np.asarray(model.K, dtype=float)
    L = np.linalg.cholesky(M)
    L_inv = np.linalg.inv(L)
    reduced = L_inv @ K @ np.swapaxes(L_inv, -1, -2)
    reduced = 0.5 * (reduced + np.swapaxes(reduced, -1, -2))
    omega2, psi = np.linalg.eigh(reduced)
    phi = np.swapaxes(np.swapaxes(L_inv, -1, -2) @ psi, -1, -2)  # (..., modes, n)
    energy = _energy(phi, M)
    dominant = np.argmax(energy, axis=-1)
    shapes = _normalise(phi, dominant)
    frequency = np.sqrt(np.clip(omega2, 0.0, None)) / (2.0 * math.pi)
    return UndampedModes(
        coordinates=model.coordinates,
        frequency_hz=frequency,
        shapes=shapes,
        energy=energy,
        names=_names(model.coordinates, model.mode_names, dominant),
    )


@dataclass(frozen=True, eq=False)
class RealModes:
    """The real eigenvalues of the state matrix: motions that decay as ``exp(lambda t)``
    without oscillating (an overdamped degree of freedom has two of them).

    Attributes
    ----------
    eigenvalues : ndarray, shape (..., r)
        lambda, 1/s (<= 0), the slowest (smallest ``|lambda|``) first.
    time_constant_s : ndarray, shape (..., r)
        ``-1 / lambda``, s (inf for lambda = 0).
    shapes : ndarray, shape (..., r, n)
        Displacement part of each eigenvector (real), dominant coordinate 1.
    energy : ndarray, shape (..., r, n)
        Kinetic-energy share of each coordinate (rows sum to 1).
    names : ndarray of str, shape (..., r)
        Name by the dominant coordinate.
    dof : ndarray of int, shape (..., r)
        The degree of freedom (index into :class:`DampedModes`' arrays) each belongs to.
    """

    eigenvalues: FloatArray
    time_constant_s: FloatArray
    shapes: FloatArray
    energy: FloatArray
    names: NDArray[np.str_]
    dof: NDArray[np.intp]


@dataclass(frozen=True, eq=False)
class DampedModes:
    """Modes of the damped model, one per degree of freedom, from the eigenvalues of A.

    A model with n coordinates has 2n eigenvalues per member: p complex pairs and
    r = 2n - 2p real ones (r is even).  The convention is a vehicle engineer's, that
    of a single degree of freedom ``m x'' + c x' + k x = 0`` with
    ``omega_n = sqrt(k / m)`` and ``zeta = c / (2 sqrt(k m))``, so there are exactly n
    modes, sorted by natural frequency:

    * an underdamped mode is a complex pair ``lambda = -zeta omega_n +- i omega_d``:
      natural frequency ``|lambda| / 2 pi`` (the undamped natural frequency
      ``omega_n``), damped frequency ``Im lambda / 2 pi``, damping ratio
      ``-Re lambda / |lambda|`` < 1;
    * an overdamped mode is a pair of real roots ``lambda_1 lambda_2 = omega_n^2``,
      ``lambda_1 + lambda_2 = -2 zeta omega_n``: natural frequency
      ``sqrt(lambda_1 lambda_2) / 2 pi``, damped frequency 0, damping ratio
      ``-(lambda_1 + lambda_2) / (2 sqrt(lambda_1 lambda_2))`` >= 1.  The real roots
      themselves, with their time constants, are kept in :attr:`real`.  Real roots are
      paired by the coordinate that dominates them (each coordinate's roots nested,
      the slowest with the fastest), or, where that leaves one alone, all nested.

    Every member of a batch must have the same p and r.

    Attributes
    ----------
    coordinates : tuple of str
    eigenvalues : ndarray of complex, shape (..., n)
        Each mode's eigenvalue, 1/s: of a pair the one with ``Im lambda > 0``, of an
        overdamped mode its faster real root (the motion across the damper that
        overdamps it; the slower root is a creep of the rest with it).
    natural_frequency_hz : ndarray, shape (..., n)
        ``omega_n / 2 pi``, Hz, ascending.
    damped_frequency_hz : ndarray, shape (..., n)
        ``Im lambda / 2 pi``, Hz (0 for an overdamped mode).
    damping_ratio : ndarray, shape (..., n)
        zeta: < 1 underdamped, >= 1 overdamped (inf for a mode with a zero root).
    oscillatory, overdamped : ndarray of bool, shape (..., n)
        A complex pair; a pair of real roots.
    shapes : ndarray of complex, shape (..., n, n)
        Displacement part of each eigenvector (of an overdamped mode: its faster
        root's), scaled so that its dominant coordinate's entry is 1.
    energy : ndarray, shape (..., n, n)
        Kinetic-energy share of each coordinate (rows sum to 1).
    names : ndarray of str, shape (..., n)
        Name by the dominant coordinate.
    real : RealModes
        The real roots, slowest first, with their time constants and modes.
    """

    coordinates: tuple[str, ...]
    eigenvalues: ComplexArray
    natural_frequency_hz: FloatArray
    damped_frequency_hz: FloatArray
    damping_ratio: FloatArray
    oscillatory: NDArray[np.bool_]
    overdamped: NDArray[np.bool_]
    shapes: ComplexArray
    energy: FloatArray
    names: NDArray[np.str_]
    real: RealModes


def _pairs(lam: FloatArray, dominant: NDArray[np.intp]) -> list[tuple[int, int]]:
    """The real roots ``lam`` (r,), slowest first, in pairs (slow, fast), one pair per
    overdamped degree of freedom: within each dominant coordinate if each has an even
    number, else over all of them; nested (the slowest with the fastest)."""
    groups: dict[int, list[int]] = {}
    for k in range(lam.size):
        groups.setdefault(int(dominant[k]), []).append(k)
    chunks = list(groups.values())
    if any(len(g) % 2 for g in chunks):
        chunks = [list(range(lam.size))]
    return [(g[i], g[-1 - i]) for g in chunks for i in range(len(g) // 2)]


@blas_limited
def damped_modes(model: LinearModel) -> DampedModes:
    """Damped modes from the eigenvalues of the state matrix A, one per degree of freedom
    (see :class:`DampedModes` for the convention).

    Parameters
    ----------
    model : LinearModel
        Any batch shape ``...``; its members must have the same numbers of
        oscillatory and overdamped modes.

    Returns
    -------
    DampedModes

    Raises
    ------
    SpectralError
        For a batch whose members differ in how many modes are overdamped.

    Examples
    --------
    >>> import motoride
    >>> from motoride.spectral.modes import damped_modes
    >>> modes = damped_modes(motoride.model())
    >>> modes.natural_frequency_hz.shape, int(modes.overdamped.sum()), modes.real.eigenvalues.shape
    ((6,), 1, (2,))
    """
    n = model.n
    model.eigenvalues()  # refuses an unstable (numerically broken) model
    A = model.state_space().A
    lam, vectors = np.linalg.eig(A)
    size = np.abs(lam)
    real = np.abs(lam.imag) <= _REAL_RTOL * size
    lam = np.where(real, lam.real + 0j, lam)
    upper = (~real) & (lam.imag > 0.0)
    counts = (upper.sum(axis=-1), real.sum(axis=-1))
    pairs, reals = (int(np.max(c, initial=0)) for c in counts)
    if np.any(counts[0] != pairs) or np.any(counts[1] != reals):
        raise SpectralError(
            f"the members of this batch of {model.name} have different numbers of overdamped "
            f"modes ({int(np.min(counts[1]))} to {reals}): compute their modes one by one"
        )
    # The upper eigenvalue of each pair, then the real ones: sort key 0, 1, drop 2.
    group = np.where(real, 1, np.where(upper, 0, 2))
    order = np.lexsort((size, group), axis=-1)[..., : pairs + reals]
    lam = np.take_along_axis(lam, order, axis=-1)
    vectors = np.take_along_axis(vectors, order[..., None, :], axis=-1)
    phi = np.swapaxes(vectors[..., :n, :], -1, -2)  # (..., modes, n)
    phi[..., pairs:, :] = phi[..., pairs:, :].real
    M = np.asarray(model.M, dtype=float)
    energy = _energy(phi, M)
    dominant = np.argmax(energy, axis=-1)
    shapes = _normalise(phi, dominant)
    names = _names(model.coordinates, model.mode_names, dominant)

    # The real roots in pairs, one per overdamped degree of freedom.
    batch = lam.shape[:-1]
    roots = lam[..., pairs:].real
    slow = np.empty(batch + (reals // 2,), dtype=np.intp)
    fast = np.empty_like(slow)
    for index in np.ndindex(*batch):
        for j, (a, b) in enumerate(_pairs(roots[index], dominant[index][pairs:])):
            slow[index + (j,)], fast[index + (j,)] = pairs + a, pairs + b
    lam_slow = np.take_along_axis(lam, slow, axis=-1).real
    lam_fast = np.take_along_axis(lam, fast, axis=-1).real
    omega_od = np.sqrt(lam_slow * lam_fast)
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta_od = np.where(omega_od > 0.0, -(lam_slow + lam_fast) / (2.0 * omega_od), np.inf)
    lam_osc = lam[..., :pairs]
    omega_osc = np.abs(lam_osc)
    zeta_osc = -lam_osc.real / np.where(omega_osc > 0.0, omega_osc, 1.0)

    keep = np.concatenate([np.broadcast_to(np.arange(pairs), batch + (pairs,)), fast], axis=-1)
    omega = np.concatenate([omega_osc, omega_od], axis=-1)
    by_frequency = np.argsort(omega, axis=-1, kind="stable")
    dof_of = np.take_along_axis(keep, by_frequency, axis=-1)  # mode -> column of lam

    zeta = np.take_along_axis(np.concatenate([zeta_osc, zeta_od], axis=-1), by_frequency, -1)
    lam_dof = np.take_along_axis(lam, dof_of, axis=-1)
    oscillatory = dof_of < pairs
    # Where each real root's degree of freedom went.
    position = np.argsort(by_frequency, axis=-1)  # column of (osc, od) -> mode
    root_dof = np.empty(batch + (reals,), dtype=np.intp)
    for index in np.ndindex(*batch):
        for j in range(reals // 2):
            mode = position[index + (pairs + j,)]
            root_dof[index + (slow[index + (j,)] - pairs,)] = mode
            root_dof[index + (fast[index + (j,)] - pairs,)] = mode
    with np.errstate(divide="ignore"):
        time_constant = np.where(roots < 0.0, -1.0 / np.where(roots < 0.0, roots, -1.0), np.inf)
    return DampedModes(
        coordinates=model.coordinates,
        eigenvalues=lam_dof,
        natural_frequency_hz=np.take_along_axis(omega, by_frequency, -1) / (2.0 * math.pi),
        damped_frequency_hz=np.where(oscillatory, np.abs(lam_dof.imag), 0.0) / (2.0 * math.pi),
        damping_ratio=zeta,
        oscillatory=oscillatory,
        overdamped=~oscillatory,
        shapes=np.take_along_axis(shapes, dof_of[..., None], axis=-2),
        energy=np.take_along_axis(energy, dof_of[..., None], axis=-2),
        names=np.take_along_axis(names, dof_of, axis=-1),
        real=RealModes(
            eigenvalues=roots,
            time_constant_s=time_constant,
            shapes=shapes[..., pairs:, :].real,
            energy=energy[..., pairs:, :],
            names=names[..., pairs:],
            dof=root_dof,
        ),
    )


def mode_summary(model: LinearModel) -> dict:
    """Modes of one parameter set as plain Python values (what ``motoride modes --json`` prints).

    Returns
    -------
    dict
        ``"modes"``: the oscillatory modes by natural frequency, each with
        ``name``, ``natural_frequency_hz``, ``damped_frequency_hz``,
        ``damping_ratio``, ``eigenvalue_per_s`` ([re, im], 1/s), ``shape``
        ({coordinate: {"magnitude", "phase_deg"}}, dominant coordinate 1 at
        0 deg) and ``energy`` ({coordinate: share});
        ``"overdamped_modes"``: the overdamped degrees of freedom, each with
        ``name``, ``natural_frequency_hz``, ``damping_ratio`` (>= 1) and its two real
        roots' ``eigenvalues_per_s`` and ``time_constants_s`` (the convention of
        :class:`DampedModes`: ``modes`` and ``overdamped_modes`` hold one entry per
        degree of freedom);
        ``"overdamped"``: the real eigenvalues, each with ``name``, ``mode`` (the
        overdamped mode it belongs to), ``eigenvalue_per_s``, ``decay_rate_per_s``,
        ``time_constant_s``, ``shape`` ({coordinate: value}) and ``energy``;
        ``"undamped_hz"``: the undamped natural frequencies, ascending, and
        ``"undamped"``: their names and shapes.

    Raises
    ------
    SpectralError
        For a batch of parameter sets.
    """
    _single(model, "mode_summary")
    damped = damped_modes(model)
    undamped = undamped_modes(model)
    coords = model.coordinates

    def energy(row: FloatArray) -> dict[str, float]:
        return {q: float(e) for q, e in zip(coords, row, strict=True)}

    modes = []
    overdamped_modes = []
    for k in range(model.n):
        lam = complex(damped.eigenvalues[k])
        shape = damped.shapes[k]
        if damped.oscillatory[k]:
            modes.append(
                {
                    "name": str(damped.names[k]),
                    "natural_frequency_hz": float(damped.natural_frequency_hz[k]),
                    "damped_frequency_hz": float(damped.damped_frequency_hz[k]),
                    "damping_ratio": float(damped.damping_ratio[k]),
                    "eigenvalue_per_s": [lam.real, lam.imag],
                    "shape": {
                        q: {
                            "magnitude": float(abs(v)),
                            "phase_deg": float(np.degrees(np.angle(v))),
                        }
                        for q, v in zip(coords, shape, strict=True)
                    },
                    "energy": energy(damped.energy[k]),
                }
            )
        else:
            roots = damped.real.eigenvalues[damped.real.dof == k]
            zeta = float(damped.damping_ratio[k])
            overdamped_modes.append(
                {
                    "name": str(damped.names[k]),
                    "natural_frequency_hz": float(damped.natural_frequency_hz[k]),
                    "damping_ratio": zeta if math.isfinite(zeta) else None,
                    "eigenvalues_per_s": [float(r) for r in roots],
                    "time_constants_s": [(-1.0 / r) if r != 0.0 else None for r in roots],
                }
            )
    real = damped.real
    overdamped = [
        {
            "name": str(real.names[k]),
            "mode": str(damped.names[real.dof[k]]),
            "eigenvalue_per_s": float(lam),
            "decay_rate_per_s": -float(lam),
            "time_constant_s": (-1.0 / float(lam)) if lam != 0.0 else None,
            "shape": {q: float(v) for q, v in zip(coords, real.shapes[k], strict=True)},
            "energy": energy(real.energy[k]),
        }
        for k, lam in enumerate(real.eigenvalues)
    ]
    return {
        "model": model.name,
        "coordinates": list(coords),
        "modes": modes,
        "overdamped_modes": overdamped_modes,
        "overdamped": overdamped,
        "undamped_hz": [float(f) for f in undamped.frequency_hz],
        "undamped": [
            {
                "name": str(undamped.names[k]),
                "frequency_hz": float(undamped.frequency_hz[k]),
                "shape": {q: float(v) for q, v in zip(coords, undamped.shapes[k], strict=True)},
            }
            for k in range(model.n)
        ],
    }
