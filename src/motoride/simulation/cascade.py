"""A chunk of parameter sets' unilateral elements with the weighting filters, as the
batched switched solver reads them (:mod:`motoride.solve.switched`).

In every element state the model's switched matrices (:meth:`Elements.system
<motoride.simulation.elements.Elements.system>`) and one ISO 2631-1 weighting filter
per weighted output, driven by that state's output, make one linear system; the
elements' event rows and the reduced outputs are rows on its state.  The filters come
after the model's states and never drive them.
"""

from __future__ import annotations

import numpy as np

from motoride.comfort.weighting import weighting_state_space
from motoride.simulation.elements import Elements
from motoride.solve.switched import System

__all__ = ["Cascade", "system_of"]


class Cascade:
    """Every parameter set's elements with the weighting filters, state by state."""

    def __init__(self, elements: Elements, channels: list[tuple[str, str | None]]):
        self.elements = elements
        self.channels = channels
        self.filters = [
            (output, weighting_state_space(weighting))
            for output, weighting in channels
            if weighting is not None
        ]
        self.nb = elements.nb
        self.n = 2 * elements.n
        self.m = 2 * elements.m
        self.size = self.n + sum(f[1][0].shape[0] for f in self.filters)

    def _pad(self, rows: np.ndarray) -> np.ndarray:
        """Rows (nb, ..., R) on the model's (x, U, 1) as rows on (x, filters, U, 1)."""
        n = self.n
        out = np.zeros(rows.shape[:-1] + (self.size + self.m + 1,))
        out[..., :n] = rows[..., :n]
        out[..., self.size :] = rows[..., n:]
        return out

    def matrices(self, state):
        A_s, B_s, g_s = self.elements.system(state)
        nb, n, size = self.nb, self.n, self.size
        A = np.zeros((nb, size, size))
        B = np.zeros((nb, size, self.m))
        g = np.zeros((nb, size))
        A[:, :n, :n], B[:, :n], g[:, :n] = A_s, B_s, g_s
        at = n
        for output, (Af, Bf, _, _) in self.filters:
            row = self.elements.output_row(output, state)  # the filter's input, (nb, R)
            block = slice(at, at + Af.shape[0])
            A[:, block, block] = Af
            A[:, block, :n] = np.einsum("f,bj->bfj", Bf, row[:, :n])
            B[:, block] = np.einsum("f,bj->bfj", Bf, row[:, n:-1])
            g[:, block] = np.outer(row[:, -1], Bf)
            at += Af.shape[0]
        return A, B, g

    def events(self, state):
        return [(element, self._pad(rows)) for element, rows in self.elements.rows(state)]

    def outputs(self, state) -> np.ndarray:
        """The channels' rows (nb, p, R) in ``state``."""
        n, size = self.n, self.size
        out = []
        filters = iter(self.filters)
        at = n
        for output, weighting in self.channels:
            row = self._pad(self.elements.output_row(output, state))
            if weighting is not None:
                _, (Af, _, Cf, Df) = next(filters)
                weighted = np.zeros_like(row)
                weighted[:, :n] = Df * row[:, :n]
                weighted[:, at : at + Af.shape[0]] = Cf
                weighted[:, size:] = Df * row[:, size:]
                row = weighted
                at += Af.shape[0]
            out.append(row)
        if not out:
            return np.zeros((self.nb, 0, size + self.m + 1))
        return np.stack(out, axis=1)


def system_of(elements: Elements, channels, x0: np.ndarray, U0: np.ndarray) -> System:
    """The solver's :class:`~motoride.solve.switched.System` of ``elements`` with the
    filters of ``channels``, from the model's states x0 (nb, 2n) with the road at U0."""
    cascade = Cascade(elements, channels)
    start = np.zeros((elements.nb, cascade.size))
    start[:, : cascade.n] = x0
    return System(
        cascade.matrices,
        cascade.events,
        cascade.outputs,
        elements.transition,
        start,
        elements.initial_states(x0, U0),
        lead=cascade.n,
    )
