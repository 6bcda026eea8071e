"""The :class:`~motoride.simulation.response.Response` of a non-linear model.

The same class, names and metrics as the linear engine's: displacements and velocities
are the integrated state, an acceleration is ``M^-1 f`` on it, a named output (tyre
load, deflection) the generated expression on it, all at the sample times; peaks are
refined between samples on the solver's dense output; r.m.s. by the trapezoidal rule as
for a linear response.  An ISO 2631-1 weighted acceleration comes from the weighting
filter integrated with the model (:mod:`motoride.simulation.nonlinear_weighting`), on
every route (one design or a batch, tyres that leave the road, stops, dampers' pieces):
the run is integrated again with the filters' states, every weighted acceleration a
metric asks for in one run, and follows the solver's tolerance, not ``dt``.  A weighted
displacement or output is the exact response of the weighting to the not-a-knot cubic
through the samples (:func:`motoride.comfort.filtering.apply_weighting`), at rest at
t = 0.
"""

from __future__ import annotations

import numpy as np

from motoride.comfort.filtering import apply_weighting
from motoride.comfort.weighting import weighting_parameters
from motoride.errors import ResponseError, check_choice
from motoride.models.outputs import QUANTITIES
from motoride.simulation.nonlinear import RTOL, solve_nonlinear
from motoride.simulation.nonlinear_elements import Elements
from motoride.simulation.nonlinear_weighting import Filters
from motoride.simulation.response import PEAK_KINDS, Peak, Response, _scalar, _Signals

__all__ = ["NonlinearResponse"]


class NonlinearResponse(Response):
    """Time history of a non-linear model (see :class:`Response`); ``solution`` is a
    :class:`~motoride.simulation.nonlinear.NonlinearSolution` and ``state_space`` None."""

    def __init__(self, solution, model):
        self.solution = solution
        self.model = model
        self.state_space = None
        self.t = solution.t
        self.coordinates = tuple(model.coordinates)
        self.inputs = tuple(model.inputs)
        self.batch_shape = solution.batch_shape
        self.displacement = _Signals(self, "displacement")
        self.velocity = _Signals(self, "velocity")
        self.acceleration = _Signals(self, "acceleration")
        self._outputs = {}
        self._road = None

    @property
    def _elements(self) -> Elements:
        """The run's switching elements, made when an output first needs them."""
        if "_made_elements" not in self.__dict__:
            solution = self.solution
            self.__dict__["_made_elements"] = Elements(
                self.model, solution.unilateral, solution.stops
            )
        return self.__dict__["_made_elements"]

    def __repr__(self) -> str:
        batch = f", batch_shape={self.batch_shape}" if self.batch_shape else ""
        return (
            f"Response({self.model.name}, non-linear, T={self.t.size}, "
            f"t_end={self.t[-1]:g} s{batch})"
        )

    def _values(self, name, x, U, model=None, flying=None) -> np.ndarray:
        """Output ``name`` of ``model`` (the response's) at states x (..., 2n) and inputs
        U (..., 2m), the tyres ``flying`` (..., W) off the road: (...)."""
        model = self.model if model is None else model
        quantity, _, target = name.partition(":")
        if quantity == "displacement":
            return x[..., model.index(target)]
        if quantity == "velocity":
            return x[..., model.n + model.index(target)]
        elements = (
            self._elements
            if model is self.model
            else Elements(model, self.solution.unilateral, self.solution.stops)
        )
        tyres = elements.flying(flying)
        if quantity == "acceleration":
            extra = elements.extra(x, U, flying, jacobians=False)
            return model.accelerations(x, U, tyres, extra)[..., model.index(target)]
        k = [o.key for o in model.outputs].index(name)
        return model.output_values(x, U, tyres)[..., k]

    def output(self, quantity: str, name: str | None = None) -> np.ndarray:
        full = self._name(quantity, name)
        if full not in self._outputs:
            # Time first, so that the batch's parameters broadcast against the states.
            x = np.moveaxis(self.solution.x, -2, 0)
            U = self.solution.U.reshape((self.t.size,) + (1,) * len(self.batch_shape) + (-1,))
            flying = self.solution.flying
            if flying is not None:
                flying = np.moveaxis(flying, -2, 0)
            with np.errstate(all="ignore"):
                values = np.moveaxis(np.asarray(self._values(full, x, U, None, flying)), 0, -1)
            values = np.broadcast_to(values, self.batch_shape + (self.t.size,)).copy()
            if not np.all(np.isfinite(values)):
                raise ResponseError(
                    f"output {full} is not finite in double precision: the model's parameters "
                    "are too extreme"
                )
            values.setflags(write=False)
            self._outputs[full] = values
        return self._outputs[full]

    def weighted(self, output: str, weighting: str) -> np.ndarray:
        full = self._name(output, None)
        weighting_parameters(weighting)
        key = f"{full}@{weighting}"
        if key not in self._outputs:
            quantity = full.partition(":")[0]
            if quantity == "acceleration":
                self._filter([(full, weighting)])
            else:
                dt = float(self.t[-1] - self.t[0]) / (self.t.size - 1)
                values = apply_weighting(weighting, self.output(full), dt, "cubic")
                values.setflags(write=False)
                self._outputs[key] = values
        return self._outputs[key]

    def _filter(self, channels) -> None:
        """The weighted accelerations ``channels`` ((output, weighting) pairs), the
        filters integrated with the model in one run again (through its pieces and
        events), kept with the outputs."""
        channels = [
            (full, w)
            for full, w in dict.fromkeys((self._name(o, None), w) for o, w in channels)
            if full.startswith("acceleration:") and f"{full}@{w}" not in self._outputs
        ]
        if not channels:
            return
        solution = self.solution
        pairs = [(full.partition(":")[2], w) for full, w in channels]
        if solution.filters is not None and set(pairs) <= set(solution.filters.channels):
            # Integrated with the run itself (the metrics ask for them up front).
            filters, filtered = solution.filters, solution.filtered
            channels = [(f"acceleration:{c}", w) for c, w in filters.channels]
        else:
            filters = Filters(self.model, pairs)
            filtered = self._filtered(filters)
        qdd = None
        if np.any(filters.D):
            qdd = np.stack([self.output("acceleration", q) for q in self.coordinates], -1)
        signals = filters.signals(filtered, qdd)  # (..., T, channels)
        for c, (full, w) in enumerate(channels):
            values = np.ascontiguousarray(signals[..., c])
            values.setflags(write=False)
            self._outputs.setdefault(f"{full}@{w}", values)

    def _filtered(self, filters: Filters) -> np.ndarray:
        """The states of ``filters`` (..., T, K), the run integrated again with them."""
        solution = self.solution
        options = solution.options
        again = solve_nonlinear(
            self.model,
            solution.excitation,
            self.t,
            solution.x[..., 0, :],
            rtol=options.get("rtol", RTOL),
            method=options.get("method", "auto"),
            contact=options.get("contact", "linear"),
            stops=solution.stops,
            filters=filters,
        )
        return again.filtered

    def peak(self, quantity: str, name: str | None = None, kind: str = "abs") -> Peak:
        """Peak of an output, refined between samples on the solver's dense output."""
        from scipy.optimize import minimize_scalar

        full = self._name(quantity, name)
        check_choice("kind", kind, PEAK_KINDS, ResponseError)
        y = self.output(full).reshape(-1, self.t.size)
        excitation, t = self.solution.excitation, self.t
        values, times, signed = [], [], []
        for b in range(y.shape[0]):
            row = y[b]
            if kind == "abs":
                k = int(np.argmax(np.abs(row)))
                sign = 1.0 if row[k] >= 0 else -1.0
            elif kind == "max":
                k, sign = int(np.argmax(row)), 1.0
            else:
                k, sign = int(np.argmin(row)), -1.0
            best_t, best_y = float(t[k]), float(row[k])
            lo, hi = float(t[max(k - 1, 0)]), float(t[min(k + 1, t.size - 1)])

            member = self.model.member(b)

            def value(s, b=b, member=member):
                x = self.solution.state(s).reshape(-1, 2 * self.model.n)[b]
                U = excitation.U(np.asarray([s]))[0]
                flying = self.solution.flying_at(s)
                if flying is not None:
                    flying = flying.reshape(-1, flying.shape[-1])[b]
                return float(np.reshape(self._values(full, x, U, member, flying), -1)[0])

            if hi > lo:
                found = minimize_scalar(
                    lambda s, sign=sign, value=value: -sign * value(s),
                    bounds=(lo, hi),
                    method="bounded",
                    options={"xatol": 1e-12 * max(1.0, hi)},
                )
                if -sign * found.fun > sign * best_y:
                    best_t, best_y = float(found.x), -sign * float(found.fun)
            values.append(abs(best_y) if kind == "abs" else best_y)
            times.append(best_t)
            signed.append(best_y)
        shape = self.batch_shape
        return Peak(
            _scalar(np.reshape(values, shape)),
            _scalar(np.reshape(times, shape)),
            _scalar(np.reshape(signed, shape)),
        )

    def summary(self, kind: str = "abs") -> dict[str, dict[str, dict[str, float]]]:
        self._single("summary")
        out = {"max_abs": {}, "t_peak": {}, "rms": {}}
        for quantity in QUANTITIES:
            for q in self.coordinates:
                peak = self.peak(quantity, q, kind)
                out["max_abs"].setdefault(quantity, {})[q] = float(peak.value)
                out["t_peak"].setdefault(quantity, {})[q] = float(peak.time)
                out["rms"].setdefault(quantity, {})[q] = float(self.rms(quantity, q))
        return out


def weighted_of(model, names) -> list[tuple[str, str]]:
    """The (coordinate, weighting) pairs of the weighted accelerations the metrics
    ``names`` of ``model`` reduce, in order (what their run integrates filters for)."""
    from motoride.simulation.metrics import channels_of, parse

    channels, _ = channels_of(parse(model, names))
    return [
        (output.partition(":")[2], weighting)
        for output, weighting in channels
        if weighting is not None and output.startswith("acceleration:")
    ]


def response_metrics(response: NonlinearResponse, names):
    """The :class:`~motoride.simulation.metrics.Metrics` ``names`` of a non-linear run, from
    its response: the same names and units as the linear engine's (a ``min_load`` is the
    least load of the tyre itself, which a non-linear model's tyre load already is)."""
    from motoride.comfort import measures
    from motoride.simulation.metrics import TIMED, channels_of, combine, parse
    from motoride.solve.stream import trapezoid_weights

    model = response.model
    metrics = parse(model, names)
    channels, wants = channels_of(metrics)
    t = response.t
    dt = float(t[-1] - t[0]) / (t.size - 1)
    weights = trapezoid_weights(t, 0, t.size)
    response._filter([c for c in channels if c[1] is not None])  # one run for them all
    merged = {}
    for output, weighting in channels:
        y = response.output(output) if weighting is None else response.weighted(output, weighting)
        y = y.reshape(-1, t.size)
        values = {}
        for reduction in wants[(output, weighting)]:
            if reduction in TIMED and weighting is None:
                peak = response.peak(output, kind="abs" if reduction == "peak" else reduction)
                values[reduction] = np.reshape(peak.value, -1)
                values[f"{reduction}_time"] = np.reshape(peak.time, -1)
            elif reduction == "rms":
                values["rms"] = np.sqrt((y * y) @ weights / (t[-1] - t[0]))
            elif reduction == "sample_peak":
                values["sample_peak"] = np.abs(y).max(axis=-1)
            elif reduction == "vdv":
                values["vdv"] = np.reshape(measures.vdv(y, dt), -1)
            elif reduction == "mtvv":
                values["mtvv"] = np.reshape(measures.mtvv(y, dt), -1)
            else:  # pragma: no cover - every reduction parse makes is above
                raise ResponseError(f"reduction {reduction} is not known")
        merged[(output, weighting)] = values
    given = {}
    for metric in metrics:
        if metric.wheel is not None:
            low = response.peak(f"tyre_load:{metric.wheel}", kind="min").value
            low = np.reshape(low, -1)
            given[metric.name] = low if metric.kind == "min_load" else (low < 0.0).astype(float)
    return combine(model, metrics, merged, given)
