"""A parameter set's unilateral elements with the weighting filters, as the batched
switched solver reads them (:mod:`motoride.solve.switched`).

In every element state the model's switched matrices (:meth:`Elements.system
<motoride.simulation.elements.Elements.system>`) and one ISO 2631-1 weighting filter
per weighted output, driven by that state's output, make one linear system; the
elements' event rows and the reduced outputs are rows on its state.
"""

from __future__ import annotations

import numpy as np

from motoride.comfort.weighting import weighting_state_space
from motoride.simulation.elements import Elements
from motoride.solve.switched import Member

__all__ = ["Cascade", "member_of"]


class Cascade:
    """One parameter set's elements with the weighting filters, state by state."""

    def __init__(self, elements: Elements, channels: list[tuple[str, str | None]]):
        self.elements = elements
        self.channels = channels
        self.filters = [
            (output, weighting_state_space(weighting))
            for output, weighting in channels
            if weighting is not None
        ]
        self.n = 2 * elements.n
        self.m = 2 * elements.m
        self.size = self.n + sum(f[1][0].shape[0] for f in self.filters)

    def _pad(self, row: np.ndarray) -> np.ndarray:
        """A row on the model's (x, U, 1) as one on the cascade's (x, filters, U, 1)."""
        n = self.n
        out = np.zeros(self.size + self.m + 1)
        out[:n] = row[:n]
        out[self.size :] = row[n:]
        return out

    def system(self, state):
        A_s, B_s, g_s = self.elements.system(state)
        n, size = self.n, self.size
        A = np.zeros((size, size))
        B = np.zeros((size, self.m))
        g = np.zeros(size)
        A[:n, :n], B[:n], g[:n] = A_s, B_s, g_s
        at = n
        for output, (Af, Bf, _, _) in self.filters:
            row = self.elements.output_row(output, state)  # the filter's input
            width = Af.shape[0]
            block = slice(at, at + width)
            A[block, block] = Af
            A[block, :n] = np.outer(Bf, row[:n])
            B[block] = np.outer(Bf, row[n:-1])
            g[block] = Bf * row[-1]
            at += width
        return A, B, g

    def events(self, state):
        return [
            (element, np.array([self._pad(r) for r in rows]))
            for element, rows in self.elements.rows(state)
        ]

    def outputs(self, state) -> np.ndarray:
        n, size = self.n, self.size
        out = []
        filters = iter(self.filters)
        at = n
        for output, weighting in self.channels:
            row = self._pad(self.elements.output_row(output, state))
            if weighting is not None:
                _, (Af, _, Cf, Df) = next(filters)
                weighted = np.zeros_like(row)
                weighted[:n] = Df * row[:n]
                weighted[at : at + Af.shape[0]] = Cf
                weighted[size:] = Df * row[size:]
                row = weighted
                at += Af.shape[0]
            out.append(row)
        return np.array(out)

    def x0(self, x: np.ndarray) -> np.ndarray:
        start = np.zeros(self.size)
        start[: self.n] = x
        return start


def member_of(elements: Elements, channels, x0: np.ndarray, U0: np.ndarray):
    """The cascade of ``elements`` with the filters of ``channels`` and its solver Member,
    from the model's state x0 (2n,) with the road at U0."""
    cascade = Cascade(elements, channels)
    state0 = elements.initial_state(x0, U0)
    member = Member(
        cascade.system,
        cascade.events,
        cascade.outputs,
        elements.transition,
        cascade.x0(x0),
        state0,
        lead=cascade.n,
    )
    return cascade, member
