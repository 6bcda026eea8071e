"""Frequency responses of a model and its spectral response to random roads.

Everything here works on a :class:`~motoride.models.linear.LinearModel`,
``M q'' + C q' + K q = K_u u + C_u u'``, and is vectorised over frequency and
over the model's batch shape ``...`` (parameter sweeps): no time simulation.

Frequency responses
    :func:`frequency_response` gives ``H(f)`` from every road input to any
    outputs of the model (``model.output_names()``: the displacement, velocity
    or acceleration of a coordinate, and the model's named outputs such as
    ``"deflection:front"`` and ``"tyre_load:rear"``).
    :meth:`FrequencyResponse.single_track` combines the inputs for one road
    track at speed V: the rear wheel meets the front wheel's profile
    ``tau = (max(x_u) - x_u) / V`` later (``model.input_delays``).
Spectral response
    :func:`response_psd` and :func:`spectral_response`: output PSDs
    ``S_y(f) = |sum_j H_j(f) exp(-i 2 pi f tau_j)|^2 G(f)`` on a road of
    spectrum G (:mod:`motoride.roads.iso8608`; the wheels of one track are
    fully coherent, with the delay as their phase) and their r.m.s. values,
    optionally frequency weighted (ISO 2631-1, :mod:`motoride.comfort`).
    :func:`speed_study` does it against speed for several road classes.

Units are SI: frequencies f in Hz, time PSDs in unit^2/Hz (one-sided).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motoride import budget
from motoride.errors import SpectralError, check_integer, check_positive, check_vector
from motoride.models.linear import LinearModel
from motoride.roads.iso8608 import DEFAULT_BAND, WAVINESS, RoadSpectrum, iso8608
from motoride.threads import blas_limited

__all__ = [
    "FrequencyResponse",
    "SpectralResponse",
    "SpeedStudy",
    "frequency_response",
    "response_psd",
    "spectral_response",
    "speed_study",
]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

_CHUNK = 1_000_000
"""Largest number of complex matrix entries one batched solve may hold at once."""

DEFAULT_F_RANGE: tuple[float, float] = (0.1, 50.0)
"""Default frequency range of a transmissibility, Hz: below the body modes to above wheel hop."""
DEFAULT_POINTS: int = 61
"""Default number of log-spaced frequencies of a transmissibility (20 per decade and more)."""


# ---------------------------------------------------------------- frequency response


def _response_matrix(
    model: LinearModel, f: FloatArray, C_y: FloatArray, D_y: FloatArray
) -> ComplexArray:
    """``H = C_y [Q; s Q] + D_y [I; s I]`` with ``(K + s C + s^2 M) Q = K_u + s C_u``.

    ``s = i 2 pi f``; returns shape (..., F, p, m).  Frequencies are taken in
    blocks so that no temporary holds more than about :data:`_CHUNK` entries.
    """
    n, m = model.n, len(model.inputs)
    p = C_y.shape[-2]
    M = np.asarray(model.M)[..., None, :, :]
    C = np.asarray(model.C)[..., None, :, :]
    K = np.asarray(model.K)[..., None, :, :]
    K_u = np.asarray(model.K_u)[..., None, :, :]
    C_u = np.asarray(model.C_u)[..., None, :, :]
    C_q, C_v = C_y[..., None, :, :n], C_y[..., None, :, n:]
    D_u, D_v = D_y[..., None, :, :m], D_y[..., None, :, m:]
    members = max(1, math.prod(model.shape))
    chunk = max(1, _CHUNK // (members * n * (n + m)))
    out = np.empty(model.shape + (f.size, p, m), dtype=complex)
    for lo in range(0, f.size, chunk):
        s = 2j * math.pi * f[lo : lo + chunk, None, None]
        Q = np.linalg.solve(K + s * (C + s * M), K_u + s * C_u)
        out[..., lo : lo + chunk, :, :] = (C_q + s * C_v) @ Q + (D_u + s * D_v)
    return out


@dataclass(frozen=True, eq=False)
class FrequencyResponse:
    """Frequency responses from every road input to named outputs.

    For a road input ``u_j = Re(U_j e^{i 2 pi f t})`` (m) alone, output k in
    steady state is ``Re(H[..., f, k, j] U_j e^{i 2 pi f t})``.

    Attributes
    ----------
    f : ndarray, shape (F,)
        Frequencies, Hz.
    H : ndarray of complex, shape (..., F, p, m)
        Output per metre of each input (unit of the output per m).
    outputs : tuple of str
        The p output names.
    units : tuple of str
        Their units (the units of H are these per m).
    inputs : tuple of str
        The m road inputs.
    input_positions : ndarray, shape (..., m)
        Signed positions of the inputs, m, positive ahead of the centre of mass.
    """

    f: FloatArray
    H: ComplexArray
    outputs: tuple[str, ...]
    units: tuple[str, ...]
    inputs: tuple[str, ...]
    input_positions: FloatArray
    _model: LinearModel = field(repr=False)

    def index(self, output: str) -> int:
        """Position of ``output`` on the p axis of :attr:`H`."""
        try:
            return self.outputs.index(output)
        except ValueError:
            raise SpectralError(
                f"output {output!r} is not in this response: it has {', '.join(self.outputs)}"
            ) from None

    def single_track(self, speed: float) -> ComplexArray:
        """Response to one road track driven at ``speed``: shape (..., F, p).

        Every input sees the same profile, each at its delay
        ``tau_j = (max(x_u) - x_u_j) / speed`` (s) behind the foremost:
        ``H_track(f) = sum_j H_j(f) exp(-i 2 pi f tau_j)``, output per metre
        of the profile under the foremost wheel.

        Raises
        ------
        SpectralError
            For a speed that is not finite and > 0.
        """
        tau = self._model.input_delays(
            check_positive("speed", speed, "m/s", SpectralError)
        )  # (..., m)
        phase = np.exp(-2j * math.pi * self.f[:, None] * tau[..., None, :])  # (..., F, m)
        return np.einsum("...fpm,...fm->...fp", self.H, phase)


@blas_limited
def frequency_response(
    model: LinearModel, f: ArrayLike, outputs: Sequence[str] | str | None = None
) -> FrequencyResponse:
    """Frequency responses of ``model`` from each road input to ``outputs``.

    Solves ``(K + s C + s^2 M) Q = K_u + s C_u`` at ``s = i 2 pi f`` for all
    frequencies and members at once, then ``H = C_y [Q; s Q] + D_y [I; s I]``.

    Parameters
    ----------
    model : LinearModel
        Any batch shape ``...``.
    f : array_like, shape (F,)
        Frequencies, Hz, finite and >= 0.
    outputs : str or sequence of str, optional
        Names from ``model.output_names()``; by default the acceleration of
        every coordinate.

    Returns
    -------
    FrequencyResponse
        ``H`` of shape (..., F, p, m).

    Examples
    --------
    >>> import motoride
    >>> from motoride.spectral.frequency import frequency_response
    >>> car = motoride.model("quarter_car")
    >>> body = car.occupants[0].coordinate("z")
    >>> H = frequency_response(car, [0.0], f"displacement:{body}").H
    >>> round(float(abs(H[0, 0, 0])), 12)     # a static road lift lifts the body as much
    1.0
    """
    freq = check_vector("f", f, "Hz", SpectralError, minimum=0.0, scalar=True)
    names = (
        [f"acceleration:{q}" for q in model.coordinates]
        if outputs is None
        else ([outputs] if isinstance(outputs, str) else list(outputs))
    )
    C_y, D_y = model.output_matrices(names)
    budget.check(
        f"a frequency response at {freq.size} frequencies",
        model.size * freq.size * (len(names) + model.n) * len(model.inputs) * 16.0 * 2,
        "ask for fewer frequencies or outputs",
        SpectralError,
    )
    with np.errstate(all="ignore"):
        H = _response_matrix(model, freq, C_y, D_y)
    if not np.all(np.isfinite(H)):
        raise SpectralError(
            f"the frequency response overflows in double precision up to f = {freq.max():g} Hz: "
            "choose lower frequencies"
        )
    return FrequencyResponse(
        f=freq,
        H=H,
        outputs=tuple(names),
        units=tuple(model.output_unit(name) for name in names),
        inputs=model.inputs,
        input_positions=np.asarray(model.input_positions),
        _model=model,
    )


# ---------------------------------------------------------------- spectral response


def _weights(
    outputs: Sequence[str], weighting: str | Mapping[str, str | None] | None
) -> list[str | None]:
    if weighting is None or isinstance(weighting, str):
        return [weighting] * len(outputs)
    unknown = set(weighting) - set(outputs)
    if unknown:
        raise SpectralError(
            f"weighting names outputs {sorted(unknown)!r} that are not among the outputs "
            f"{list(outputs)!r}"
        )
    return [weighting.get(name) for name in outputs]


def _weighted(H: ComplexArray, f: FloatArray, weights: Sequence[str | None]) -> ComplexArray:
    """Multiply each output column of ``H`` (..., F, p) by its ISO 2631-1 weighting."""
    from motoride.comfort import frequency_weighting

    if all(w is None for w in weights):
        return H
    factors = np.ones(f.shape + (len(weights),), dtype=complex)
    for k, name in enumerate(weights):
        if name is not None:
            factors[..., k] = frequency_weighting(name, f)
    return H * factors


def _log_grid(n1: float, n2: float, n_points: int) -> FloatArray:
    return np.geomspace(n1, n2, n_points)


@blas_limited
def response_psd(
    model: LinearModel,
    road: RoadSpectrum,
    speed: float,
    f: ArrayLike,
    outputs: Sequence[str] | str | None = None,
    weighting: str | Mapping[str, str | None] | None = None,
) -> FloatArray:
    """One-sided PSD of outputs driven along one road track of spectrum ``road``.

    ``S_y(f) = |W(f)|^2 |sum_j H_j(f) exp(-i 2 pi f tau_j)|^2 G(f)`` with
    ``G(f) = Gd(f / V) / V`` and the wheel delays ``tau_j`` of
    :meth:`FrequencyResponse.single_track`: the wheels of the track see the
    same profile, fully coherent.  Zero outside the road's band.

    Parameters
    ----------
    model : LinearModel
        Any batch shape ``...``.
    road : RoadSpectrum
    speed : float
        Vehicle speed V, m/s, > 0.
    f : array_like, shape (F,)
        Frequencies, Hz, >= 0.
    outputs : str or sequence of str, optional
        Output names (default: every coordinate's acceleration).
    weighting : str or mapping, optional
        An ISO 2631-1 weighting name (``"Wk"``, ...) for every output, or a
        mapping of output name to weighting name (or None).

    Returns
    -------
    ndarray, shape (..., F, p)
        (unit of the output)^2 / Hz.
    """
    if not isinstance(road, RoadSpectrum):
        raise SpectralError(f"road = {road!r} is not allowed: must be a RoadSpectrum")
    speed = check_positive("speed", speed, "m/s", SpectralError)
    response = frequency_response(model, f, outputs)
    track = response.single_track(speed)
    track = _weighted(track, response.f, _weights(response.outputs, weighting))
    return np.abs(track) ** 2 * road.psd_time(response.f, speed)[:, None]


@dataclass(frozen=True, eq=False)
class SpectralResponse:
    """Output spectra and r.m.s. values of a model driven along a random road.

    Attributes
    ----------
    outputs : tuple of str
        The p outputs.
    units : tuple of str
        Their units.
    weighting : tuple of (str or None)
        The ISO 2631-1 weighting applied to each output, if any.
    speed : float
        m/s.
    road : RoadSpectrum
    f : ndarray, shape (F,)
        Frequencies of the spectra, Hz: log-spaced over the road's band at
        ``speed``.
    psd : ndarray, shape (..., F, p)
        One-sided output PSDs, unit^2/Hz.
    mean_square : ndarray, shape (..., p)
        Integrals of ``psd`` over ``f``, unit^2.
    rms : ndarray, shape (..., p)
        ``sqrt(mean_square)``, unit.
    """

    outputs: tuple[str, ...]
    units: tuple[str, ...]
    weighting: tuple[str | None, ...]
    speed: float
    road: RoadSpectrum
    f: FloatArray
    psd: FloatArray
    mean_square: FloatArray
    rms: FloatArray

    def __getitem__(self, output: str) -> float | FloatArray:
        """r.m.s. of ``output`` (a float for one parameter set)."""
        try:
            k = self.outputs.index(output)
        except ValueError:
            raise SpectralError(
                f"output {output!r} is not in this response: it has {', '.join(self.outputs)}"
            ) from None
        value = self.rms[..., k]
        return float(value) if np.ndim(value) == 0 else value

    def variance_of_mean_square(self, duration: float) -> FloatArray:
        """Variance of the mean square measured over ``duration`` s of a Gaussian record, unit^4.

        For a stationary Gaussian output with one-sided PSD S(f), the time
        average of y^2 over a long record of length T has variance
        ``(1/T) int S(f)^2 df`` (Bendat & Piersol, *Random Data*, the
        variance of a mean-square estimate).  Shape (..., p).
        """
        duration = check_positive("duration", duration, "s", SpectralError)
        return np.trapezoid(self.psd**2, self.f, axis=-2) / duration


@blas_limited
def spectral_response(
    model: LinearModel,
    road: RoadSpectrum,
    speed: float,
    outputs: Sequence[str] | str | None = None,
    weighting: str | Mapping[str, str | None] | None = None,
    n_points: int = 4000,
) -> SpectralResponse:
    """Output PSDs and r.m.s. values of ``model`` on a random road, from its frequency responses.

    The PSDs of :func:`response_psd` are integrated over the road's band at
    ``speed``, ``V n1 <= f <= V n2``, by the trapezoidal rule on ``n_points``
    log-spaced frequencies (4000 over the default band keeps the integral of
    the paper's motorcycle within about 1e-6 of its converged value).

    Parameters
    ----------
    model : LinearModel
        Any batch shape ``...``.
    road : RoadSpectrum
        E.g. ``iso8608("C")``.
    speed : float
        m/s, > 0.
    outputs, weighting
        As for :func:`response_psd`.
    n_points : int
        Number of frequencies, >= 16.

    Returns
    -------
    SpectralResponse

    Raises
    ------
    SpectralError
        For a bad speed, output name, weighting name or ``n_points``.

    Examples
    --------
    >>> import motoride
    >>> from motoride.spectral.frequency import spectral_response
    >>> from motoride.roads import iso8608
    >>> bike = motoride.model()
    >>> rider = bike.comfort_output
    >>> out = spectral_response(bike, iso8608("C"), 13.88, rider, weighting="Wk")
    >>> 0.1 < out[rider] < 10.0
    True
    """
    if not isinstance(road, RoadSpectrum):
        raise SpectralError(f"road = {road!r} is not allowed: must be a RoadSpectrum")
    speed = check_positive("speed", speed, "m/s", SpectralError)
    n_points = check_integer("n_points", n_points, 16, None, SpectralError)
    f = _log_grid(*road.band_hz(speed), n_points)
    response = frequency_response(model, f, outputs)
    weights = _weights(response.outputs, weighting)
    track = _weighted(response.single_track(speed), f, weights)
    psd = np.abs(track) ** 2 * road.psd_time(f, speed)[:, None]
    mean_square = np.trapezoid(psd, f, axis=-2)
    return SpectralResponse(
        outputs=response.outputs,
        units=response.units,
        weighting=tuple(weights),
        speed=speed,
        road=road,
        f=f,
        psd=psd,
        mean_square=mean_square,
        rms=np.sqrt(mean_square),
    )


@dataclass(frozen=True, eq=False)
class SpeedStudy:
    """r.m.s. of one output against speed for several road classes.

    Attributes
    ----------
    speeds : ndarray, shape (S,)
        m/s.
    classes : tuple of str
        Road classes (or labels of custom levels), C of them.
    gd_n0 : ndarray, shape (C,)
        Their ``Gd(n0)``, m^3.
    output : str
    unit : str
    weighting : str or None
    rms : ndarray, shape (..., C, S)
        r.m.s. of the (weighted) output; ``...`` is the model's batch shape.
    parameters : mapping of str to ndarray
        The model's parameters that vary across the batch (for labels).
    """

    speeds: FloatArray
    classes: tuple[str, ...]
    gd_n0: FloatArray
    output: str
    unit: str
    weighting: str | None
    rms: FloatArray
    parameters: Mapping[str, FloatArray]


@blas_limited
def speed_study(
    model: LinearModel,
    speeds: ArrayLike,
    classes: Sequence[str] = ("A", "B", "C", "D", "E"),
    output: str | None = None,
    weighting: str | None = "Wk",
    band: Sequence[float] = DEFAULT_BAND,
    waviness: float = WAVINESS,
    n_points: int = 2000,
) -> SpeedStudy:
    """Weighted r.m.s. of an output against speed, for each road class, in the frequency domain.

    The output's mean square is linear in ``Gd(n0)``, so it is computed once
    per speed for a unit level and scaled by each class.  All speeds and
    members are evaluated at once: at speed V the integration runs over
    ``n_points`` log-spaced spatial frequencies of the band, ``f = V n``.

    Parameters
    ----------
    model : LinearModel
        Any batch shape ``...`` (e.g. a castor sweep).
    speeds : array_like, shape (S,)
        m/s, each > 0.
    classes : sequence of str
        ISO 8608 classes.
    output : str, optional
        Output name; default ``model.comfort_output`` (the rider's acceleration).
    weighting : str or None
        ISO 2631-1 weighting of the output; ``"Wk"`` (vertical, seated) by default.
    band, waviness
        As for :func:`iso8608`.
    n_points : int
        Frequencies per speed, >= 16.

    Returns
    -------
    SpeedStudy
        ``rms`` of shape (..., C, S).
    """
    speeds = check_vector("speeds", speeds, "m/s", SpectralError, above=0.0, scalar=True)
    n_points = check_integer("n_points", n_points, 16, None, SpectralError)
    spectra = [iso8608(c, band=band, waviness=waviness) for c in classes]
    if not spectra:
        raise SpectralError("classes = () is not allowed: name at least one road class")
    name = model.comfort_output if output is None else output
    model.output_matrices([name])
    unit_road = spectra[0].scaled(1.0)
    n = _log_grid(*unit_road.band, n_points)
    f = (speeds[:, None] * n[None, :]).reshape(-1)  # (S K,)
    response = frequency_response(model, f, name)
    tau = model.input_delays(1.0)  # (..., m) at 1 m/s; scale by 1/V
    phase = np.exp(
        -2j * math.pi * n[None, :, None] * tau[..., None, None, :]
    )  # f tau_j(V) = n V tau_j(1)/V = n tau_j(1): independent of V
    H = response.H[..., 0, :].reshape(model.shape + (speeds.size, n.size, len(model.inputs)))
    track = np.sum(H * phase, axis=-1)  # (..., S, K)
    if weighting is not None:
        from motoride.comfort import frequency_weighting

        track = track * frequency_weighting(weighting, f).reshape(speeds.size, n.size)
    # int |H(V n)|^2 Gd(n)/V d(V n) = int |H(V n)|^2 Gd(n) dn
    unit_ms = np.trapezoid(np.abs(track) ** 2 * unit_road.psd(n), n, axis=-1)  # (..., S)
    gd = np.array([s.gd_n0 for s in spectra])
    rms = np.sqrt(unit_ms[..., None, :] * gd[:, None])
    varying = {key: np.asarray(value) for key, value in model.parameters.items() if np.ndim(value)}
    return SpeedStudy(
        speeds=speeds,
        classes=tuple(s.road_class or s.label for s in spectra),
        gd_n0=gd,
        output=name,
        unit=model.output_unit(name),
        weighting=weighting,
        rms=rms,
        parameters=MappingProxyType(varying),
    )
