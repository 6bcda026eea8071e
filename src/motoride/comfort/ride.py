"""ISO 2631-1 evaluation of a signal, of a response's coordinate, and of a vehicle's occupants."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from motoride.comfort.filtering import apply_weighting
from motoride.comfort.measures import (
    BASIC_METHOD_CREST_FACTOR,
    INTEGRATION_TIME,
    MTVV_RATIO_LIMIT,
    RUNNING_METHODS,
    VDV_RATIO_LIMIT,
    _scalar,
    crest_factor,
    mtvv,
    rms,
    vdv,
)
from motoride.comfort.scale import (
    AXIS_WEIGHTINGS,
    comfort_categories,
    comfort_label,
    multiplying_factors,
    vibration_total_value,
)
from motoride.comfort.weighting import Method, weighting_parameters
from motoride.errors import ComfortError, check_choice, check_positive

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ComfortEvaluation",
    "OccupantComfort",
    "RideComfort",
    "evaluate",
    "evaluate_response",
    "ride_comfort",
]


@dataclass(frozen=True)
class ComfortEvaluation:
    """ISO 2631-1 evaluation of one frequency-weighted signal.

    Each numeric attribute is a float, or an array of shape (...) for a batch.

    Attributes
    ----------
    weighting : str
        The weighting applied (``"Wk"``, ``"We"``, ...).
    unit : str
        ``"m/s^2"`` or ``"rad/s^2"`` (the unit of a_w, peak and MTVV).
    duration : float
        T, the evaluated record's length, s.
    a_w : float or ndarray
        Weighted r.m.s. value (6.1, eq. 1).
    peak : float or ndarray
        Largest |a_w(t)| over the samples.
    crest_factor : float or ndarray
        peak / a_w (6.2.1).
    vdv : float or ndarray
        Vibration dose value (6.3.2, eq. 5), m/s^1.75 (rad/s^1.75 for We).
    mtvv : float or ndarray
        Maximum transient vibration value (6.3.1, eq. 4).
    running : str
        Running r.m.s. averaging used for the MTVV (``"linear"`` or ``"exponential"``).
    tau : float
        Its integration time, s.
    """

    weighting: str
    unit: str
    duration: float
    a_w: float | NDArray[np.float64]
    peak: float | NDArray[np.float64]
    crest_factor: float | NDArray[np.float64]
    vdv: float | NDArray[np.float64]
    mtvv: float | NDArray[np.float64]
    running: str = "linear"
    tau: float = INTEGRATION_TIME

    @property
    def mtvv_ratio(self) -> float | NDArray[np.float64]:
        """MTVV / a_w, dimensionless (6.3.3, eq. 6; :data:`MTVV_RATIO_LIMIT`)."""
        return _scalar(np.asarray(self.mtvv) / np.asarray(self.a_w))

    @property
    def vdv_ratio(self) -> float | NDArray[np.float64]:
        """VDV / (a_w T^(1/4)), dimensionless (6.3.3, eq. 7; :data:`VDV_RATIO_LIMIT`)."""
        return _scalar(np.asarray(self.vdv) / (np.asarray(self.a_w) * self.duration**0.25))

    @property
    def additional_methods_advised(self) -> bool | NDArray[np.bool_]:
        """True where the basic method may not be enough: crest factor > 9
        (6.2.1), MTVV/a_w > 1.5 or VDV/(a_w T^(1/4)) > 1.75 (6.3.3)."""
        advised = (
            (np.asarray(self.crest_factor) > BASIC_METHOD_CREST_FACTOR)
            | (np.asarray(self.mtvv_ratio) > MTVV_RATIO_LIMIT)
            | (np.asarray(self.vdv_ratio) > VDV_RATIO_LIMIT)
        )
        return bool(advised) if advised.ndim == 0 else advised

    @property
    def basic_method_sufficient(self) -> bool | NDArray[np.bool_]:
        """Not :attr:`additional_methods_advised`."""
        advised = np.asarray(self.additional_methods_advised)
        return bool(~advised) if advised.ndim == 0 else ~advised

    @property
    def categories(self) -> tuple[str, ...] | NDArray[np.object_]:
        """Annex C comfort reactions of a_w (:func:`comfort_categories`).

        Raises
        ------
        ComfortError
            For a rotational signal (rad/s^2): the scale is in m/s^2.
        """
        self._translational("categories")
        return comfort_categories(self.a_w)

    @property
    def label(self) -> str | NDArray[np.object_]:
        """The categories as one string (:func:`comfort_label`)."""
        self._translational("label")
        return comfort_label(self.a_w)

    def _translational(self, what: str) -> None:
        if self.unit != "m/s^2":
            raise ComfortError(
                f"{what} of a {self.unit} signal is not defined: "
                "the comfort scale of ISO 2631-1 Annex C is in m/s^2"
            )

    def as_dict(self) -> dict[str, object]:
        """Plain values for JSON (unbatched evaluations only)."""
        if np.ndim(self.a_w):
            raise ComfortError(
                f"as_dict needs a single evaluation, not a batch of shape {np.shape(self.a_w)}"
            )
        out: dict[str, object] = {
            "weighting": self.weighting,
            "unit": self.unit,
            "duration": self.duration,
            "a_w": float(self.a_w),
            "peak": float(self.peak),
            "crest_factor": float(self.crest_factor),
            "vdv": float(self.vdv),
            "mtvv": float(self.mtvv),
            "running": self.running,
            "tau": self.tau,
            "mtvv_ratio": float(self.mtvv_ratio),
            "vdv_ratio": float(self.vdv_ratio),
            "basic_method_sufficient": bool(self.basic_method_sufficient),
        }
        if self.unit == "m/s^2":
            out["categories"] = list(self.categories)
        return out


def evaluate(
    signal: ArrayLike,
    dt: float,
    weighting: str = "Wk",
    *,
    method: Method = "cubic",
    running: str = "linear",
    tau: float = INTEGRATION_TIME,
    t_start: float = 0.0,
) -> ComfortEvaluation:
    """Weight an acceleration and evaluate it by ISO 2631-1 clause 6.

    Parameters
    ----------
    signal : array_like of float, shape (n,) or (..., n)
        Unweighted acceleration samples from t = 0, time on the last axis:
        m/s^2, or rad/s^2 for ``We``.
    dt : float
        Sampling interval, s (> 0).
    weighting : str, optional
        ``"Wk"`` (vertical, the default), ``"Wd"``, ``"We"`` (rotational), ...
    method : {"cubic", "linear", "fft"}, optional
        Passed to :func:`apply_weighting`.
    running : {"linear", "exponential"}, optional
        Running r.m.s. for the MTVV (:func:`running_rms`).
    tau : float, optional
        Its integration time, s (1 s).
    t_start : float, optional
        Start of the evaluated interval, s (>= 0).  The whole record is
        weighted (the filter starts at rest at t = 0); the metrics use the
        samples from the first one at or after ``t_start``.

    Returns
    -------
    ComfortEvaluation

    Raises
    ------
    ComfortError
        Bad weighting, method, ``dt``, ``tau``, ``running``; a ``t_start``
        that leaves fewer than 2 samples; a bad or all-zero signal.
    """
    return _evaluate_weighted(
        apply_weighting(weighting, signal, dt, method), dt, weighting, running, tau, t_start
    )


def _evaluate_weighted(y, dt, weighting, running, tau, t_start) -> ComfortEvaluation:
    """:func:`evaluate` of an acceleration already weighted by ``weighting``."""
    p = weighting_parameters(weighting)
    step = check_positive("dt", dt, "s", ComfortError)
    n = y.shape[-1]
    try:
        start = math.nan if isinstance(t_start, bool | str | bytes) else float(t_start)
    except (TypeError, ValueError):
        start = math.nan
    end = step * (n - 1)
    first = math.ceil(start / step - 1e-9) if math.isfinite(start) else -1
    if not math.isfinite(start) or start < 0.0 or first > n - 2:
        raise ComfortError(
            f"t_start = {t_start!r} s is not allowed: must be >= 0 and leave at least "
            f"2 samples before the record's end at {end:g} s"
        )
    y = y[..., first:]
    return ComfortEvaluation(
        weighting=p.name,
        unit=p.unit,
        duration=step * (y.shape[-1] - 1),
        a_w=rms(y, step),
        peak=_scalar(np.max(np.abs(y), axis=-1)),
        crest_factor=crest_factor(y, step),
        vdv=vdv(y, step),
        mtvv=mtvv(y, step, tau, running),
        running=check_choice("running", running, RUNNING_METHODS, ComfortError),
        tau=check_positive("tau", tau, "s", ComfortError),
    )


def _response_dt(response: Simulated) -> float:
    t = np.asarray(response.t, dtype=np.float64)
    if t.size < 2:
        raise ComfortError(f"response has {t.size} sample: an evaluation needs at least 2")
    step = float(t[-1] - t[0]) / (t.size - 1)
    if not np.allclose(np.diff(t), step, rtol=1e-9, atol=1e-12):
        raise ComfortError("response.t is not uniform: the evaluation needs equal time steps")
    return step


@runtime_checkable
class Simulated(Protocol):
    """What an evaluation reads of a simulated response (a :class:`motoride.Response`):
    its model (occupants, rotations), uniform sample times ``t`` (s), a coordinate's
    signal and a weighted output solved exactly with the model."""

    model: object
    t: np.ndarray
    batch_shape: tuple[int, ...]

    def signal(self, quantity: str, coordinate: str | None = None) -> np.ndarray: ...

    def weighted(self, output: str, weighting: str) -> np.ndarray: ...


def _response(response: object) -> Simulated:
    if not isinstance(response, Simulated):
        raise ComfortError(
            f"response = {type(response).__name__} is not allowed: must be a Response "
            "(from motoride.simulate)"
        )
    return response


def evaluate_response(
    response: Simulated,
    coordinate: str,
    weighting: str | None = None,
    *,
    method: str = "exact",
    running: str = "linear",
    tau: float = INTEGRATION_TIME,
    t_start: float = 0.0,
) -> ComfortEvaluation:
    """ISO 2631-1 evaluation of one coordinate's acceleration in a Response.

    Parameters
    ----------
    response : motoride.simulation.response.Response
        A simulated response (any batch shape (...)), from rest at t = 0.
    coordinate : str
        One of ``response.coordinates``.
    weighting : str, optional
        Default ``"We"`` for a rotation of the model (rotational, ISO 2631-1
        Annex A), ``"Wk"`` (vertical) for every other coordinate.
    method : {"exact", "cubic", "linear", "fft"}
        ``"exact"`` (the default) solves the weighting filter with the model as
        one linear system, so the weighted acceleration at the samples is the
        exact response; the others weight the samples (:func:`apply_weighting`).
    running, tau, t_start
        As :func:`evaluate`.

    Returns
    -------
    ComfortEvaluation
        Attributes of shape ``response.batch_shape``.

    Raises
    ------
    ComfortError
        As :func:`evaluate`; a non-uniform time grid.
    motoride.ResponseError
        Unknown coordinate.
    """
    response = _response(response)
    signal = response.signal("acceleration", coordinate)
    if weighting is None:
        weighting = "We" if coordinate in response.model.rotations else "Wk"
    step = _response_dt(response)
    band = weighting_parameters(weighting).f2
    if step > 0.5 / band * (1.0 + 1e-9):
        raise ComfortError(
            f"dt = {step:.6g} s is not allowed for {weighting}: its band reaches {band:g} Hz, "
            f"so the samples must be at most {0.5 / band:.4g} s apart"
        )
    if method == "exact":
        weighted = response.weighted(f"acceleration:{coordinate}", weighting)
        return _evaluate_weighted(weighted, step, weighting, running, tau, t_start)
    return evaluate(
        signal,
        step,
        weighting,
        method=method,
        running=running,
        tau=tau,
        t_start=t_start,
    )


@dataclass(frozen=True)
class OccupantComfort:
    """ISO 2631-1 comfort of one occupant: every axis, and their vector sum.

    Attributes
    ----------
    name : str
    posture : str
    coordinates : mapping of str to str
        Axis (``"z"``, ``"r_y"``, ...) to the coordinate whose acceleration it is.
    axes : mapping of str to ComfortEvaluation
        Evaluation of each axis with its weighting (Wk for z, Wd for x and y,
        We for rotations).
    factors : mapping of str to float
        Multiplying factors k of the axes in the vector sum (clause 8.2).
    total : float or ndarray
        Vibration total value a_v (6.5, eq. 10), m/s^2, over the axes that
        have a factor for the posture.
    """

    name: str
    posture: str
    coordinates: Mapping[str, str]
    axes: Mapping[str, ComfortEvaluation]
    factors: Mapping[str, float]
    total: float | NDArray[np.float64]

    @property
    def main(self) -> ComfortEvaluation:
        """The vertical axis (z), or the first translational axis, or the first axis."""
        for axis in ("z", "x", "y"):
            if axis in self.axes:
                return self.axes[axis]
        return next(iter(self.axes.values()))

    @property
    def total_categories(self) -> tuple[str, ...] | NDArray[np.object_]:
        """Annex C categories of :attr:`total`."""
        return comfort_categories(self.total)


@dataclass(frozen=True)
class RideComfort:
    """ISO 2631-1 comfort of a vehicle's occupants.

    Attributes
    ----------
    occupants : mapping of str to OccupantComfort
        Every occupant the model declares (or that was asked for), each with
        all its axes.
    points : mapping of str to ComfortEvaluation
        Each occupant's main (vertical) evaluation, Wk weighted.
    coordinates : mapping of str to str
        The coordinate of each point's main axis.
    total : mapping of str to float or ndarray
        Vibration total value a_v of each occupant (6.5, eq. 10), m/s^2.
    posture : mapping of str to str
        Each occupant's posture.
    """

    occupants: Mapping[str, OccupantComfort]

    @property
    def points(self) -> Mapping[str, ComfortEvaluation]:
        return MappingProxyType({name: o.main for name, o in self.occupants.items()})

    @property
    def coordinates(self) -> Mapping[str, str]:
        out = {}
        for name, o in self.occupants.items():
            axis = next(a for a, e in o.axes.items() if e is o.main)
            out[name] = o.coordinates[axis]
        return MappingProxyType(out)

    @property
    def total(self) -> Mapping[str, float | NDArray[np.float64]]:
        return MappingProxyType({name: o.total for name, o in self.occupants.items()})

    def total_categories(self, point: str) -> tuple[str, ...] | NDArray[np.object_]:
        """Annex C categories of ``total[point]``."""
        return comfort_categories(self._occupant(point).total)

    def _occupant(self, point: str) -> OccupantComfort:
        try:
            return self.occupants[point]
        except (KeyError, TypeError):
            allowed = ", ".join(self.occupants)
            raise ComfortError(f"unknown occupant {point!r}: allowed are {allowed}") from None

    def as_dict(self) -> dict[str, object]:
        """Plain values for JSON (unbatched only)."""
        out: dict[str, object] = {}
        for name, occupant in self.occupants.items():
            main = occupant.main
            entry = main.as_dict()
            entry["coordinate"] = self.coordinates[name]
            entry["posture"] = occupant.posture
            entry["a_v"] = float(occupant.total)
            entry["a_v_categories"] = list(occupant.total_categories)
            entry["factors"] = dict(occupant.factors)
            entry["axes"] = {
                axis: dict(e.as_dict(), coordinate=occupant.coordinates[axis])
                for axis, e in occupant.axes.items()
            }
            out[name] = entry
        return out


def ride_comfort(
    response: Simulated,
    occupants: Sequence[str] | None = None,
    *,
    method: str = "exact",
    running: str = "linear",
    tau: float = INTEGRATION_TIME,
    t_start: float = 0.0,
) -> RideComfort:
    """ISO 2631-1 comfort of a simulated vehicle's occupants.

    Each occupant the model declares (its axes and posture are in the model
    file) is evaluated on every axis it has, with the axis's weighting (Wk
    vertical, Wd horizontal, We rotational), and the vibration total value
    of the axes with a multiplying factor for its posture (clause 8.2) is formed.

    Parameters
    ----------
    response : motoride.simulation.response.Response
        Any batch shape (...).
    occupants : sequence of str, optional
        The occupants to evaluate; default every one of the model's.
    method, running, tau, t_start
        As :func:`evaluate`.

    Returns
    -------
    RideComfort

    Raises
    ------
    ComfortError
        As :func:`evaluate`; a model without occupants; an unknown occupant.
    """
    response = _response(response)
    model = response.model
    if not model.occupants:
        raise ComfortError(
            f"model {model.name} declares no occupants: evaluate a coordinate with "
            "evaluate_response(response, coordinate)"
        )
    declared = {o.name: o for o in model.occupants}
    names = list(declared) if occupants is None else list(occupants)
    for name in names:
        if name not in declared:
            raise ComfortError(
                f"unknown occupant {name!r} for model {model.name}: allowed are "
                f"{', '.join(declared)}"
            )
    options = {"method": method, "running": running, "tau": tau, "t_start": t_start}
    cache: dict[tuple[str, str], ComfortEvaluation] = {}
    evaluated = {}
    for name in names:
        occupant = declared[name]
        factors = multiplying_factors(occupant.posture)
        axes = {}
        for axis, coordinate in occupant.axes:
            weighting = AXIS_WEIGHTINGS[axis]
            key = (coordinate, weighting)
            if key not in cache:
                cache[key] = evaluate_response(response, coordinate, weighting, **options)
            axes[axis] = cache[key]
        used = {axis: factors[axis] for axis in axes if axis in factors}
        total = vibration_total_value(
            {axis: axes[axis].a_w for axis in used}, occupant.posture, "comfort"
        )
        evaluated[name] = OccupantComfort(
            name=name,
            posture=occupant.posture,
            coordinates=MappingProxyType(dict(occupant.axes)),
            axes=MappingProxyType(axes),
            factors=MappingProxyType(used),
            total=total,
        )
    return RideComfort(occupants=MappingProxyType(evaluated))
