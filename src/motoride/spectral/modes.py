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
class DampedModes:
    """Modes of the damped model, from the eigenvalues of the state matrix A.

    A model with n coordinates has 2n eigenvalues per member: p complex pairs
    and r = 2n - 2p real ones.  Each pair is one oscillatory mode, listed once
    by its eigenvalue with ``Im lambda > 0``; each real eigenvalue is an
    overdamped mode.  So there are ``p + r`` modes: the oscillatory ones by
    natural frequency, then the overdamped ones by ``|lambda|``.  Every member
    of a batch must have the same p and r.

    Attributes
    ----------
    coordinates : tuple of str
    eigenvalues : ndarray of complex, shape (..., p + r)
        lambda, 1/s.
    natural_frequency_hz : ndarray, shape (..., p + r)
        ``|lambda| / 2 pi``, Hz (for a real eigenvalue: its corner frequency).
    damped_frequency_hz : ndarray, shape (..., p + r)
        ``Im lambda / 2 pi``, Hz (0 for a real eigenvalue).
    damping_ratio : ndarray, shape (..., p + r)
        ``-Re lambda / |lambda|`` (1 for a real eigenvalue).
    oscillatory, overdamped : ndarray of bool, shape (..., p + r)
        A complex pair; a real eigenvalue.
    shapes : ndarray of complex, shape (..., p + r, n)
        Displacement part of each eigenvector, scaled so that its dominant
        coordinate's entry is 1.
    energy : ndarray, shape (..., p + r, n)
        Kinetic-energy share of each coordinate (rows sum to 1).
    names : ndarray of str, shape (..., p + r)
        Name by the dominant coordinate.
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


def damped_modes(model: LinearModel) -> DampedModes:
    """Damped modes from the eigenvalues of the state matrix A, one per pair.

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
    >>> int(modes.oscillatory.sum()), int(modes.overdamped.sum())
    (5, 2)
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
    # Keep the upper eigenvalue of each pair, then the real ones: sort key 0, 1, drop 2.
    group = np.where(real, 1, np.where(upper, 0, 2))
    order = np.lexsort((size, group), axis=-1)[..., : pairs + reals]
    lam = np.take_along_axis(lam, order, axis=-1)
    real = np.take_along_axis(real, order, axis=-1)
    vectors = np.take_along_axis(vectors, order[..., None, :], axis=-1)
    phi = np.swapaxes(vectors[..., :n, :], -1, -2)  # (..., modes, n)
    phi = np.where(real[..., None], phi.real + 0j, phi)
    energy = _energy(phi, np.asarray(model.M, dtype=float))
    dominant = np.argmax(energy, axis=-1)
    size = np.abs(lam)
    safe = np.where(size > 0.0, size, 1.0)
    zeta = np.where(size > 0.0, -lam.real / safe, 0.0)
    return DampedModes(
        coordinates=model.coordinates,
        eigenvalues=lam,
        natural_frequency_hz=size / (2.0 * math.pi),
        damped_frequency_hz=np.abs(lam.imag) / (2.0 * math.pi),
        damping_ratio=zeta,
        oscillatory=~real,
        overdamped=real,
        shapes=_normalise(phi, dominant),
        energy=energy,
        names=_names(model.coordinates, model.mode_names, dominant),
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
        ``"overdamped"``: the real eigenvalues, each with ``name``,
        ``eigenvalue_per_s``, ``decay_rate_per_s``, ``time_constant_s``,
        ``shape`` ({coordinate: value}) and ``energy``;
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
    overdamped = []
    for k in range(damped.eigenvalues.size):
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
            overdamped.append(
                {
                    "name": str(damped.names[k]),
                    "eigenvalue_per_s": lam.real,
                    "decay_rate_per_s": -lam.real,
                    "time_constant_s": (-1.0 / lam.real) if lam.real != 0.0 else None,
                    "shape": {q: float(v.real) for q, v in zip(coords, shape, strict=True)},
                    "energy": energy(damped.energy[k]),
                }
            )
    return {
        "model": model.name,
        "coordinates": list(coords),
        "modes": modes,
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
