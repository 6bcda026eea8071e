"""Metrics of a batch of parameter sets, streamed: no history is kept.

The model and one ISO 2631-1 weighting filter per weighted channel are one linear
system (:class:`Cascade`), solved exactly chunk by chunk of members and reduced
block by block over time (:func:`motoride.solve.stream.reduce`): memory grows with
neither the record nor the batch, and a weighted acceleration is as exact as the
unweighted one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from motoride import budget
from motoride.comfort.weighting import weighting_state_space
from motoride.errors import UntrustedResultError
from motoride.simulation.metrics import Metrics, channels_of, combine, parse
from motoride.solve.solution import plan
from motoride.solve.stream import reduce
from motoride.threads import blas_limited

__all__ = ["Cascade", "stream_metrics", "weighted_signal"]

_MEMBERS_BYTES = 2 * 2**20
"""About how much memory the solution of one chunk of members may take (a chunk's
work stays in the processor's caches; chunks are spread over threads)."""


class Cascade:
    """The model with one ISO 2631-1 weighting filter per weighted channel, chunk by chunk.

    ``chunk(lo, hi)`` gives A (k, N', N'), B (k, N', P), C (k, p, N'), D (k, p, P)
    of members lo..hi-1 with the plain outputs first, then the weighted ones, in
    the given order: only a chunk's matrices exist at a time, the model's state
    space and output rows too (a chunk of a big batch is a part of it,
    :meth:`LinearModel.subset`), so that memory does not grow with the batch.
    """

    def __init__(self, model, outputs: list[str], weighted: list[tuple[str, str]]):
        self.nb = model.size
        self.N, self.P = 2 * model.n, 2 * len(model.inputs)
        self.filters = [weighting_state_space(weighting) for _, weighting in weighted]
        self.size = self.N + sum(f[0].shape[0] for f in self.filters)
        self._outputs, self._weighted = list(outputs), list(weighted)
        self._model = model
        self._arrays = None  # (A, B, plain rows, filter rows) of every member, if held
        if next(model.parts()) is model:  # the batch is worked on whole
            self._arrays = self._rows(model)
        else:
            self._rows(model.member(0))  # unknown outputs are refused now, not in a chunk

    def _rows(self, model):
        """(A, B, (C, D) of the plain outputs or None, [(C_in, D_in)] of each weighted
        output) of every member of ``model``, flat: (k, N, N), (k, N, P), ..."""
        ss = model.state_space()
        k, N, P = model.size, self.N, self.P
        return (ss.A.reshape(k, N, N), ss.B.reshape(k, N, P), *self._output_rows(model, k))

    def _output_rows(self, source, k: int):
        """The plain and the weighted outputs' rows, flat over k members, of ``source``: a
        model or a model's derivative (anything with ``output_matrices``)."""
        N, P = self.N, self.P
        plain = None
        if self._outputs:
            C, D = source.output_matrices(self._outputs)
            plain = (C.reshape(k, -1, N), D.reshape(k, -1, P))
        weighted = []
        for output, _ in self._weighted:
            C_in, D_in = source.output_matrices([output])
            weighted.append((C_in.reshape(k, N), D_in.reshape(k, P)))
        return plain, weighted

    def _chunk_rows(self, lo: int, hi: int):
        if self._arrays is not None:
            A, B, plain, weighted = self._arrays
            if plain is not None:
                plain = (plain[0][lo:hi], plain[1][lo:hi])
            weighted = [(C[lo:hi], D[lo:hi]) for C, D in weighted]
            return A[lo:hi], B[lo:hi], plain, weighted
        return self._rows(self._model.subset(np.arange(lo, hi)))

    def derivative(self, d) -> Cascade:
        """The same cascade differentiated with respect to one parameter: every matrix is
        linear in the model's (A, B, output rows), and the filters do not depend on it.

        ``d`` is the model's :class:`motoride.models.derivatives.Derivative`.
        """
        out = object.__new__(Cascade)
        nb, N, P = self.nb, self.N, self.P
        out.nb, out.N, out.P, out.size = nb, N, P, self.size
        out._outputs, out._weighted, out._model = self._outputs, self._weighted, self._model
        dA = np.broadcast_to(d.A, d.model.shape + (N, N)).reshape(nb, N, N)
        dB = np.broadcast_to(d.B, d.model.shape + (N, P)).reshape(nb, N, P)
        # The filters' own matrices do not depend on the parameter; their input does.
        out.filters = [
            (np.zeros_like(Aw), Bw, np.zeros_like(Cw), Dw) for Aw, Bw, Cw, Dw in self.filters
        ]
        out._arrays = (dA, dB, *self._output_rows(d, nb))
        return out

    def chunk(self, lo: int, hi: int):
        N, P, size = self.N, self.P, self.size
        k = hi - lo
        A, B, plain, weighted = self._chunk_rows(lo, hi)
        A2 = np.zeros((k, size, size))
        B2 = np.zeros((k, size, P))
        A2[:, :N, :N] = A
        B2[:, :N] = B
        rows_C, rows_D = [], []
        if plain is not None:
            C, D = plain
            rows_C.append(np.concatenate([C, np.zeros((k, C.shape[1], size - N))], axis=2))
            rows_D.append(D)
        offset = N
        for (Aw, Bw, Cw, Dw), (C_in, D_in) in zip(self.filters, weighted, strict=True):
            width = Aw.shape[0]
            block = slice(offset, offset + width)
            A2[:, block, block] = Aw
            A2[:, block, :N] = Bw[None, :, None] * C_in[:, None, :]
            B2[:, block] = Bw[None, :, None] * D_in[:, None, :]
            row = np.zeros((k, 1, size))
            row[:, 0, :N] = Dw * C_in
            row[:, 0, block] = Cw
            rows_C.append(row)
            rows_D.append((Dw * D_in)[:, None, :])
            offset += width
        return A2, B2, np.concatenate(rows_C, axis=1), np.concatenate(rows_D, axis=1)


@blas_limited
def stream_metrics(
    model,
    excitation,
    t: np.ndarray,
    names: Sequence[str],
    x0: np.ndarray | None = None,
    *,
    verify: bool = True,
    block: int | None = None,
    members_per_chunk: int | None = None,
    threads: int | None = None,
) -> Metrics:
    """Metrics of ``model`` driven by ``excitation`` over the grid ``t``, streamed.

    Members are solved in chunks, each chunk's outputs reduced block by block
    over time: no history is kept.

    Parameters
    ----------
    model : LinearModel
        Any batch shape.
    excitation
        ``road.excitation(delays)``, the same for every member.
    t : ndarray, shape (T,)
        Uniform time grid, s, from 0.
    names : sequence of str
        Metric names (:func:`parse`).
    x0 : ndarray, shape (..., 2n), optional
        Initial state of the model (the weighting filters start at rest).
    verify : bool
        Check each chunk's solution against rounding (as :func:`motoride.solve.solve`).
    block : int, optional
        Samples per time block.
    members_per_chunk : int, optional
        Parameter sets solved together (default: as many as fit the processor's
        caches, and at least one chunk per thread).  Fixed, the results do not
        depend on the number of threads: studies fix it.
    threads : int, optional
        Threads to spread the chunks over (default :func:`motoride.budget.threads`).

    Returns
    -------
    Metrics
    """
    metrics = parse(model, names)
    channels, wants = channels_of(metrics)
    plain = [c for c in channels if c[1] is None]
    weighted = [c for c in channels if c[1] is not None]
    order = plain + weighted
    augmented = Cascade(model, [o for o, _ in plain], [(o, w) for o, w in weighted])
    nb, size = augmented.nb, augmented.size
    initial = None
    if x0 is not None:
        initial = np.broadcast_to(x0, model.shape + (2 * model.n,)).reshape(nb, -1)
    per_member = 16.0 * size * size * 8  # the plan: a few matrices of the state's size
    if hasattr(excitation, "knot_times"):
        knots = sum(k.size for k in excitation.knot_times)
        per_member += 16.0 * knots * size  # the modal states at the knots
    workers = budget.threads() if threads is None else max(1, int(threads))
    if members_per_chunk is None:
        chunk = int(max(1, min(-(-nb // workers), _MEMBERS_BYTES // max(1.0, per_member))))
    else:
        chunk = max(1, min(nb, int(members_per_chunk)))
    budget.check(
        f"the solution of {chunk} parameter set(s) at a time",
        chunk * per_member * 2 * min(workers, -(-nb // chunk)),
        "simulate fewer parameter sets or a shorter record",
    )
    wanted = [wants[c] for c in order]

    def solve_chunk(lo: int) -> dict:
        hi = min(nb, lo + chunk)
        A, B, C, D = augmented.chunk(lo, hi)
        start = np.zeros((hi - lo, size))
        if initial is not None:
            start[:, : 2 * model.n] = initial[lo:hi]
        with np.errstate(all="ignore"):
            try:
                part = plan(A, B, excitation, t, start, verify=verify, split=augmented.N)
            except UntrustedResultError as error:
                raise UntrustedResultError(str(error), lo + error.member) from None
            return reduce(part.project(C, D), t, wanted, block=block)

    starts = range(0, nb, chunk)
    if workers > 1 and len(starts) > 1:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(min(workers, len(starts))) as pool:
            results = list(pool.map(solve_chunk, starts))
    else:
        results = [solve_chunk(lo) for lo in starts]
    values = {c: {} for c in order}
    for result in results:
        for j, c in enumerate(order):
            for reduction, by_column in result.items():
                if j in by_column:
                    values[c].setdefault(reduction, []).append(by_column[j])
    merged = {
        c: {reduction: np.concatenate(parts) for reduction, parts in by.items()}
        for c, by in values.items()
    }
    return combine(model, metrics, merged)


@blas_limited
def weighted_signal(
    model, excitation, t: np.ndarray, output: str, weighting: str, x0=None
) -> np.ndarray:
    """The ISO 2631-1 weighted ``output`` on the grid ``t``, exact: shape (..., T).

    The weighting filter is solved with the model as one linear system, at rest
    at t = 0.
    """
    A, B, C, D = Cascade(model, [], [(output, weighting)]).chunk(0, model.size)
    nb, size = A.shape[0], A.shape[1]
    start = np.zeros((nb, size))
    if x0 is not None:
        start[:, : 2 * model.n] = np.broadcast_to(x0, model.shape + (2 * model.n,)).reshape(nb, -1)
    with np.errstate(all="ignore"):  # overflow in a result the check then refuses
        solved = plan(A, B, excitation, t, start, split=2 * model.n)
        y = solved.project(C, D).block(t)
    return y[:, 0].reshape(model.shape + (t.size,))
