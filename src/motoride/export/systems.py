"""A model as a python-control or SciPy state-space system, every signal named.

The state is the model's ``x = (q, q')``; the outputs are every name of
``model.output_names()`` (displacement, velocity and acceleration of each
coordinate, then the model's named outputs: tyre loads, deflections, ...).  The
inputs are one of:

``"road"``
    The road heights under each wheel and their rates, ``U = (u, u')``, as
    motoride's own state space has them: exact, no approximation.
``"track"``
    One road travelled at ``speed``: the height under the foremost wheel and its
    rate (``road_height``, ``road_rate``); every other wheel meets the same road
    ``(max(x_u) - x_j) / speed`` later, a delay a state-space system can only
    approximate: each is a Pade approximant of order ``pade_order`` (numerator and
    denominator of that degree), one for the height and one for the rate of each
    delayed wheel, whose states are named ``pade:<input>:<k>`` and
    ``pade:<input>_dot:<k>``.

python-control is an optional dependency (``pip install 'motoride[control]'``);
SciPy is motoride's own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from motoride.errors import (
    ExportError,
    check_choice,
    check_integer,
    check_positive,
    optional_import,
)
from motoride.models.linear import LinearModel
from motoride.models.nonlinear import NonlinearModel

__all__ = [
    "INPUTS",
    "PADE_ORDER",
    "NamedSystem",
    "ScipySystem",
    "pade",
    "system",
    "to_control",
    "to_scipy",
]

INPUTS = ("road", "track")
"""What a system's inputs may be (see the module docstring)."""
PADE_ORDER = 6
"""Order of the Pade approximant of each wheelbase delay of a ``"track"`` system."""
TRACK_INPUTS = ("road_height", "road_rate")
"""The inputs of a ``"track"`` system: height (m) and rate (m/s) under the foremost wheel."""


@dataclass(frozen=True)
class NamedSystem:
    """``x' = A x + B u``, ``y = C x + D u``, with the name of every state, input, output.

    Attributes
    ----------
    A, B, C, D : ndarray
        Shapes (N, N), (N, I), (O, N), (O, I).
    states, inputs, outputs : tuple of str
    units : tuple of str
        The SI unit of each output.
    name : str
        The model's name.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    units: tuple[str, ...]
    name: str


class ScipySystem(NamedTuple):
    """A :class:`scipy.signal.StateSpace` and the names of its signals, in its order."""

    system: object
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]


def pade(delay: float, order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A state-space realisation of the Pade approximant of ``exp(-s delay)``.

    The [order/order] approximant ``N(-s delay) / N(s delay)`` with
    ``N(z) = sum_k c_k z^k``, ``c_k = (2n-k)! n! / ((2n)! k! (n-k)!)``, realised in
    companion form in ``z = s delay`` and scaled back by ``1 / delay`` (well
    conditioned whatever the delay).

    Returns
    -------
    a, b, c, d : ndarray, shapes (n, n), (n, 1), (1, n), (1, 1)
    """
    n = order
    coefficients = [
        math.factorial(2 * n - k)
        * math.factorial(n)
        / (math.factorial(2 * n) * math.factorial(k) * math.factorial(n - k))
        for k in range(n + 1)
    ]
    # Denominator and numerator in z, highest power first, made monic.
    den = np.array(coefficients[::-1]) / coefficients[n]
    num = np.array([c * (-1) ** k for k, c in enumerate(coefficients)][::-1]) / coefficients[n]
    d = num[0]
    rest = num[1:] - d * den[1:]  # the strictly proper part's numerator, z^(n-1) first
    a = np.zeros((n, n))
    a[0, :] = -den[1:]
    a[1:, :-1] = np.eye(n - 1)
    b = np.zeros((n, 1))
    b[0, 0] = 1.0
    c = rest[None, :]
    return a / delay, b / delay, c, np.array([[d]])


def system(
    model: LinearModel,
    inputs: str = "road",
    *,
    speed: float | None = None,
    pade_order: int = PADE_ORDER,
) -> NamedSystem:
    """The numbers and names of ``model``'s state-space system (one parameter set).

    Parameters
    ----------
    model : LinearModel or NonlinearModel
        One parameter set (``model.shape == ()``); a non-linear model is taken as
        its linearisation about its equilibrium (:meth:`NonlinearModel.linearize`).
    inputs : {"road", "track"}
        See the module docstring.
    speed : float, m/s
        With ``"track"`` only, and needed there.
    pade_order : int
        With ``"track"``: the order of each delay's Pade approximant, 1 to 20.

    Raises
    ------
    ExportError
        For a batch of models, an unknown ``inputs``, a speed without
        ``"track"`` or none with it, an order outside 1-20.
    """
    if isinstance(model, NonlinearModel):
        model = model.linearize()
    if model.shape != ():
        raise ExportError(
            f"a batch of {model.size} parameter sets is not allowed: a state-space system "
            "is one parameter set (take model.member(i))"
        )
    check_choice("inputs", inputs, INPUTS, ExportError)
    ss = model.state_space()
    names = model.output_names()
    C, D = model.output_matrices(names)
    units = tuple(model.output_unit(name) for name in names)
    if inputs == "road":
        if speed is not None:
            raise ExportError(
                "a speed is not allowed with inputs 'road': each wheel's road is an input of "
                "its own; give inputs 'track' for one road travelled at a speed"
            )
        return NamedSystem(
            np.array(ss.A), np.array(ss.B), C, D, ss.states, ss.inputs, names, units, model.name
        )
    if speed is None:
        raise ExportError(
            "inputs 'track' needs a speed (m/s, --speed): the wheelbase delays depend on it"
        )
    speed = check_positive("speed", speed, "m/s", ExportError)
    order = check_integer("pade_order", pade_order, 1, 20, ExportError)
    delays = model.input_delays(speed)
    m = len(model.inputs)
    # The delays as one system from (h, h') to U = (u, u'), then in series with the model.
    blocks, states = [], []
    Dp = np.zeros((2 * m, 2))
    for half, source in ((0, ""), (1, "_dot")):
        for j, name in enumerate(model.inputs):
            row = half * m + j
            if delays[j] == 0.0:
                Dp[row, half] = 1.0
                continue
            a, b, c, d = pade(float(delays[j]), order)
            blocks.append((row, half, a, b, c))
            Dp[row, half] = d[0, 0]
            states += [f"pade:{name}{source}:{k}" for k in range(order)]
    k = len(states)
    Ap, Bp, Cp = np.zeros((k, k)), np.zeros((k, 2)), np.zeros((2 * m, k))
    at = 0
    for row, half, a, b, c in blocks:
        Ap[at : at + order, at : at + order] = a
        Bp[at : at + order, half] = b[:, 0]
        Cp[row, at : at + order] = c[0]
        at += order
    nx = ss.A.shape[0]
    A = np.zeros((nx + k, nx + k))
    A[:nx, :nx] = ss.A
    A[:nx, nx:] = ss.B @ Cp
    A[nx:, nx:] = Ap
    B = np.vstack([ss.B @ Dp, Bp])
    return NamedSystem(
        A,
        B,
        np.hstack([C, D @ Cp]),
        D @ Dp,
        ss.states + tuple(states),
        TRACK_INPUTS,
        names,
        units,
        model.name,
    )


def to_control(
    model: LinearModel,
    inputs: str = "road",
    *,
    speed: float | None = None,
    pade_order: int = PADE_ORDER,
):
    """``model`` as a :class:`control.StateSpace` with named states, inputs and outputs.

    Arguments as :func:`system`.  Needs python-control
    (``pip install 'motoride[control]'``).

    Examples
    --------
    >>> import motoride
    >>> from motoride.export import to_control
    >>> car = motoride.model("quarter_car")
    >>> sys = to_control(car)                                      # doctest: +SKIP
    >>> sys.output_labels == list(car.output_names())              # doctest: +SKIP
    True
    """
    control = optional_import("control", "a python-control system", "control")
    named = system(model, inputs, speed=speed, pade_order=pade_order)
    return control.ss(
        named.A,
        named.B,
        named.C,
        named.D,
        states=list(named.states),
        inputs=list(named.inputs),
        outputs=list(named.outputs),
        name=named.name,
    )


def to_scipy(
    model: LinearModel,
    inputs: str = "road",
    *,
    speed: float | None = None,
    pade_order: int = PADE_ORDER,
) -> ScipySystem:
    """``model`` as a :class:`scipy.signal.StateSpace`, with its signals' names alongside.

    Arguments as :func:`system`.
    """
    from scipy import signal

    named = system(model, inputs, speed=speed, pade_order=pade_order)
    return ScipySystem(
        signal.StateSpace(named.A, named.B, named.C, named.D),
        named.states,
        named.inputs,
        named.outputs,
    )
