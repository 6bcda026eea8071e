"""``Response``: a simulated time history of a model, by output name, with exact peaks.

Units: displacements in m (rotations in rad), velocities in m/s (rad/s),
accelerations in m/s^2 (rad/s^2), the model's named outputs in theirs (a tyre
load in N); times in s.  Outputs are computed when first asked for, from the
continuous solution: displacements and velocities are the state itself.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from motoride.comfort.weighting import weighting_parameters
from motoride.errors import ResponseError, check_choice, check_real, optional_import
from motoride.models import outputs
from motoride.models.linear import LinearModel
from motoride.models.outputs import QUANTITIES
from motoride.simulation.streaming import weighted_signal
from motoride.solve.peaks import refined_row, refined_rows
from motoride.solve.stream import trapezoid_weights
from motoride.threads import blas_limited

if TYPE_CHECKING:
    from motoride.solve import Solution

__all__ = ["PEAK_KINDS", "Peak", "Response"]

PEAK_KINDS = ("abs", "max", "min")
"""``abs``: largest |y|; ``max``: largest y; ``min``: smallest (most negative) y."""


@dataclass(frozen=True)
class Peak:
    """An extreme of a signal of the continuous solution and when it happens.

    Attributes
    ----------
    value : float or ndarray, shape (...)
        The peak (units of the signal): |y| for ``kind="abs"`` (the default:
        the largest magnitude, whatever its sign), y itself for ``"max"`` and
        ``"min"``.
    time : float or ndarray, shape (...)
        Its time, s.
    signed : float or ndarray, shape (...)
        y at that time, with its sign (equal to ``value`` for ``"max"`` and
        ``"min"``; ``-value`` for an ``"abs"`` peak that is a trough).
    """

    value: float | np.ndarray
    time: float | np.ndarray
    signed: float | np.ndarray


class _Signals(Mapping):
    """One quantity of every coordinate, computed on first use (read only)."""

    def __init__(self, response: Response, quantity: str):
        self._response = response
        self._quantity = quantity

    def __getitem__(self, coordinate: str) -> np.ndarray:
        if coordinate not in self._response.coordinates:
            raise KeyError(coordinate)
        return self._response.output(f"{self._quantity}:{coordinate}")

    def __iter__(self) -> Iterator[str]:
        return iter(self._response.coordinates)

    def __len__(self) -> int:
        return len(self._response.coordinates)

    def __repr__(self) -> str:
        return f"<{self._quantity} of {', '.join(self._response.coordinates)}>"


class Response:
    """Time history of a model driven by a road.

    Attributes
    ----------
    model : motoride.LinearModel
        The model (and parameter sets) that was simulated.
    t : ndarray, shape (T,)
        Sample times, s, from 0.
    coordinates, inputs : tuple of str
        Coordinate and road input names, as the model's.
    displacement, velocity, acceleration : mapping of str to ndarray, shape (..., T)
        Each coordinate's signal at ``t``; ``...`` is the batch shape of the model.
    road : mapping of str to ndarray, shape (T,)
        Road height under each input, m.
    batch_shape : tuple of int
    solution : motoride.solve.Solution
        The continuous solution behind the samples: evaluate any linear output
        ``c . x + d . U`` of it, between samples too (``solution.evaluate``,
        ``solution.output``, :func:`motoride.solve.refine_peak`).
    state_space : motoride.StateSpace
        The state-space form the response was solved in.
    """

    def __init__(self, solution: Solution, model: LinearModel):
        self.solution = solution
        self.model = model
        self.state_space = model.state_space()
        self.t: np.ndarray = solution.t
        self.coordinates: tuple[str, ...] = tuple(model.coordinates)
        self.inputs: tuple[str, ...] = tuple(model.inputs)
        self.batch_shape: tuple[int, ...] = solution.batch_shape
        self.displacement: Mapping[str, np.ndarray] = _Signals(self, "displacement")
        self.velocity: Mapping[str, np.ndarray] = _Signals(self, "velocity")
        self.acceleration: Mapping[str, np.ndarray] = _Signals(self, "acceleration")
        self._outputs: dict[str, np.ndarray] = {}
        self._road: Mapping[str, np.ndarray] | None = None
        self._coordinates: tuple[dict[str, int], object] | None = None

    def __repr__(self) -> str:
        batch = f", batch_shape={self.batch_shape}" if self.batch_shape else ""
        return f"Response({self.model.name}, T={self.t.size}, t_end={self.t[-1]:g} s{batch})"

    @property
    def road(self) -> Mapping[str, np.ndarray]:
        """Road height under each input at ``t``, m."""
        if self._road is None:
            U = self.solution.U.reshape(-1, self.t.size, self.solution.U.shape[-1])[0]
            self._road = {name: U[:, j] for j, name in enumerate(self.inputs)}
        return self._road

    # ---------------------------------------------------------------- outputs

    def _name(self, quantity: str, name: str | None) -> str:
        """The output name ``"<quantity>:<name>"`` of a (quantity, name) or a full name,
        checked (:func:`motoride.models.outputs.check`)."""
        if name is None:
            if not isinstance(quantity, str) or ":" not in quantity:
                raise ResponseError(
                    f"output {quantity!r} is not allowed: give (quantity, name), e.g. "
                    "('acceleration', coordinate), or a full name such as 'tyre_load:<wheel>'"
                )
            return outputs.check(self.model, quantity)
        return outputs.check(self.model, f"{quantity}:{name}")

    def _rows(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        C, D = self.model.output_matrices([name])
        return C[..., 0, :], D[..., 0, :]

    @blas_limited
    def output(self, quantity: str, name: str | None = None) -> np.ndarray:
        """Any output of the model at ``t``, shape (..., T).

        ``output("acceleration", coordinate)``, ``output("tyre_load:front")``:
        every name of ``model.output_names()``.
        """
        full = self._name(quantity, name)
        if full not in self._outputs:
            kind, _, target = full.partition(":")
            x = self.solution.x
            if kind == "displacement":
                values = x[..., self.model.index(target)]
            elif kind == "velocity":
                values = x[..., self.model.n + self.model.index(target)]
            else:
                c, d = self._rows(full)
                with np.errstate(all="ignore"):
                    values = self.solution.output(c[..., None, :], d[..., None, :])[..., 0]
            if not np.all(np.isfinite(values)):
                raise ResponseError(
                    f"output {full} is not finite in double precision: the model's parameters "
                    "are too extreme"
                )
            values.setflags(write=False)
            self._outputs[full] = values
        return self._outputs[full]

    @blas_limited
    def weighted(self, output: str, weighting: str) -> np.ndarray:
        """``output`` weighted by an ISO 2631-1 weighting (``"Wk"``, ``"We"``, ...), exact.

        The weighting filter, at rest at t = 0, is solved with the model as one
        linear system driven by the same road: the samples are those of the
        exact weighted signal, shape (..., T), not a filtering of samples.
        """
        full = self._name(output, None)
        weighting_parameters(weighting)
        key = f"{full}@{weighting}"
        if key not in self._outputs:
            x0 = self.solution.x[..., 0, :]
            values = weighted_signal(
                self.model, self.solution.excitation, self.t, full, weighting, x0
            )
            values.setflags(write=False)
            self._outputs[key] = values
        return self._outputs[key]

    def signal(self, quantity: str, coordinate: str | None = None) -> np.ndarray:
        """Same as :meth:`output`."""
        return self.output(quantity, coordinate)

    @blas_limited
    def peak(self, quantity: str, name: str | None = None, kind: str = "abs") -> Peak:
        """Peak of an output of the continuous solution, refined between samples.

        Parameters
        ----------
        quantity, name : str
            ``("acceleration", coordinate)``, or one full output name.
        kind : {"abs", "max", "min"}
            Largest |y| (the default: the largest magnitude, reported as a
            positive value, with the signed value in :attr:`Peak.signed`),
            largest y, or smallest y.
        """
        full = self._name(quantity, name)
        check_choice("kind", kind, PEAK_KINDS, ResponseError)
        if not self.batch_shape:
            names, projection = self._coordinate_outputs()
            row = names.get(full)
            if row is not None:  # summary()'s figure, for the grid cost of this output
                return Peak(*refined_row(self.solution, projection, row, kind))
        C, D = self.model.output_matrices([full])  # checked rows: (..., 1, N), (..., 1, P)
        nb = self.solution.plan.n_members
        rows = C.reshape(nb, 1, -1), D.reshape(nb, 1, -1)
        value, time, signed = (
            a.reshape(self.batch_shape) for a in refined_rows(self.solution, *rows, [kind])
        )
        return Peak(_scalar(value), _scalar(time), _scalar(signed))

    @blas_limited
    def rms(
        self,
        quantity: str,
        name: str | None = None,
        t_start: float = 0.0,
        t_end: float | None = None,
    ) -> float | np.ndarray:
        """Root mean square of an output over [t_start, t_end] (default: the whole record).

        ``sqrt(1/(t_end - t_start) * integral of y^2 dt)``, the integral by the
        trapezoidal rule on the samples.
        """
        y = self.output(quantity, name)
        start = check_real("t_start", t_start, "s", ResponseError)
        stop = (
            float(self.t[-1]) if t_end is None else check_real("t_end", t_end, "s", ResponseError)
        )
        if not 0.0 <= start < stop <= self.t[-1] + 1e-12:
            raise ResponseError(
                f"interval [{start!r}, {stop!r}] s is not allowed: must satisfy "
                f"0 <= t_start < t_end <= {self.t[-1]:g}"
            )
        inside = (self.t >= start - 1e-12) & (self.t <= stop + 1e-12)
        t = self.t[inside]
        if t.size < 2:
            raise ResponseError(
                f"interval [{start!r}, {stop!r}] s holds {t.size} sample: an r.m.s. needs 2"
            )
        mean_square = np.trapezoid(y[..., inside] ** 2, t, axis=-1) / (t[-1] - t[0])
        return _scalar(np.sqrt(mean_square))

    @blas_limited
    def summary(self, kind: str = "abs") -> dict[str, dict[str, dict[str, float]]]:
        """Peaks, their times and r.m.s. of every coordinate's signals, as plain floats.

        Returns ``{"max_abs": {quantity: {coordinate: peak}}, "t_peak": ...,
        "rms": ...}`` (unbatched responses only).
        """
        self._single("summary")
        check_choice("kind", kind, PEAK_KINDS, ResponseError)
        outputs, projection = self._coordinate_outputs()
        names = list(outputs)
        rows = projection.C, projection.D
        y = self.solution.grid_outputs(*rows, projection)  # (1, q, T)
        kinds = [kind] * len(names)
        values, times, _ = (
            a[0] for a in refined_rows(self.solution, *rows, kinds, y=y, projection=projection)
        )
        weights = trapezoid_weights(self.t, 0, self.t.size)
        squares = np.multiply(y[0], y[0], out=y[0])  # y is this call's own: no second copy
        rms = np.sqrt(np.matmul(squares, weights) / (self.t[-1] - self.t[0]))
        out: dict[str, dict[str, dict[str, float]]] = {}
        for key, column in (("max_abs", values), ("t_peak", times), ("rms", rms)):
            table = out[key] = {}
            for name, value in zip(names, column.tolist(), strict=True):
                quantity, _, q = name.partition(":")
                table.setdefault(quantity, {})[q] = value
        return out

    def _coordinate_outputs(self) -> tuple[dict[str, int], object]:
        """Every quantity of every coordinate (:meth:`summary`'s outputs), each name's row,
        and the plan's projection onto them, made once: a peak of one of them is its row
        of the summary, with the same roundings."""
        if self._coordinates is None:
            names = self.model.output_names()[: len(QUANTITIES) * len(self.coordinates)]
            C, D = self.model.output_matrices(names)
            projection = self.solution.plan.project(C[None], D[None])
            self._coordinates = {name: j for j, name in enumerate(names)}, projection
        return self._coordinates

    def _single(self, what: str) -> None:
        if self.batch_shape:
            raise ResponseError(
                f"{what} needs a single parameter set, not a batch of shape {self.batch_shape}"
            )

    def columns(self) -> dict[str, np.ndarray]:
        """Every signal as a named column: ``t``, the road inputs, then
        ``<quantity>_<coordinate>`` for each quantity and coordinate, then the
        model's named outputs as ``<quantity>_<name>``."""
        self._single("columns")
        columns = {"t": self.t}
        columns.update(self.road)
        for quantity in QUANTITIES:
            for q in self.coordinates:
                columns[f"{quantity}_{q}"] = self.output(quantity, q)
        for o in self.model.outputs:
            columns[f"{o.quantity}_{o.name}"] = self.output(o.key)
        return columns

    def to_dataframe(self):
        """A ``pandas.DataFrame`` of :meth:`columns` (needs pandas)."""
        pandas = optional_import("pandas", "Response.to_dataframe()")
        return pandas.DataFrame(self.columns())

    def to_csv(self, path: str | Path, overwrite: bool = False) -> Path:
        """Write :meth:`columns` as CSV, atomically; an existing file only with ``overwrite``.

        Returns
        -------
        Path
            The file written.
        """
        from motoride import files

        target = files.target(path, option="path", overwrite=overwrite)
        columns = self.columns()
        data = np.column_stack(list(columns.values()))

        def write(temporary: Path) -> None:
            np.savetxt(
                temporary, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g"
            )

        return files.write(target, write, overwrite=overwrite, option="path")


def _scalar(value):
    array = np.asarray(value)
    return float(array) if array.ndim == 0 else array
