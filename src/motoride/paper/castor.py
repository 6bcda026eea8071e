"""The paper's castor-angle study: Tables 2 and 3 reproduced, and which reading does it.

The paper leaves open how several things were done.  Each open point is an axis
of a :class:`Reading`:

``seat``
    ``"matrices"``: the seat 0.25 m behind the centre of mass, as the printed
    matrices (16) have it; ``"energy"``: 0.25 m ahead, as the energy (8) has it.
``rear_input``
    ``"paper"``: eq. (18) as printed, ``xi_r = xi_0 sin(2 pi nu t + t_1)``;
    ``"delay"``: the rear wheel meets the front's road ``t_1`` later.
``rear_reduced``
    False: Table 1's ``k_sr``, ``c_sr`` are the vertical equivalents already;
    True: they are the spring-damper's own and eq. (5) with gamma = 145 deg
    reduces them.
``peak``
    ``"down"``: Table 2's "maximum acceleration" is the largest downward
    acceleration, ``-min a(t)``; ``"abs"``: the largest ``|a(t)|``.
``rms``
    ``"plain"``: Table 3 is the r.m.s. of the rider's acceleration over 0-10 s;
    ``"Wk"``: of the ISO 2631-1 Wk-weighted acceleration.

:func:`search` scores every combination against the printed tables;
:data:`PAPER_READING` is the one that reproduces them and the default.
:data:`PHYSICAL_READING` is the physically corrected model: a true wheelbase
delay and sign-blind peaks.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np

from motoride.models.linear import LinearModel
from motoride.models.make import model as make_model
from motoride.models.parameters import rear_equivalent
from motoride.paper.tables import CASTOR_DEG, TABLE2, TABLE2_COLUMNS, TABLE3
from motoride.roads import Sine
from motoride.simulation import drive, simulate
from motoride.simulation.response import Response

SEAT_POSITIONS = {"matrices": -0.25, "energy": 0.25}
"""Seat position x_v (m, positive ahead of the centre of mass) of each reading."""
GAMMA_DEG = 145.0
"""Table 1's inclination of the rear spring-damper group."""
T_END = 10.0
DT = 1e-3
"""The paper's 10 s, sampled at 1 ms (10,001 samples)."""

AXES = {
    "seat": tuple(SEAT_POSITIONS),
    "rear_input": ("paper", "delay"),
    "rear_reduced": (False, True),
    "peak": ("down", "abs"),
    "rms": ("plain", "Wk"),
}


@dataclass(frozen=True)
class Reading:
    """One reading of the paper's open points (see the module docstring)."""

    seat: str = "matrices"
    rear_input: str = "paper"
    rear_reduced: bool = False
    peak: str = "down"
    rms: str = "plain"

    def __post_init__(self):
        for axis, allowed in AXES.items():
            if getattr(self, axis) not in allowed:
                raise ValueError(f"{axis} = {getattr(self, axis)!r}: allowed are {allowed}")

    @property
    def label(self) -> str:
        reduced = "reduced" if self.rear_reduced else "as listed"
        return (
            f"seat {self.seat}, rear input {self.rear_input}, k_sr/c_sr {reduced}, "
            f"peak {self.peak}, r.m.s. {self.rms}"
        )

    def model(self, castor_deg=CASTOR_DEG) -> LinearModel:
        """The motorcycle of this reading for each castor angle (a batch)."""
        overrides = {
            "castor_deg": np.asarray(castor_deg, dtype=float),
            "x_v": SEAT_POSITIONS[self.seat],
        }
        if self.rear_reduced:
            listed = make_model("motorcycle").parameters  # Table 1's k_sr and c_sr
            k_sr, c_sr = rear_equivalent(float(listed["k_sr"]), float(listed["c_sr"]), GAMMA_DEG)
            overrides.update(k_sr=k_sr, c_sr=c_sr)
        return make_model("motorcycle", **overrides)

    def road(self) -> Sine:
        return Sine(rear_input=self.rear_input)


PAPER_READING = Reading()
"""The reading that reproduces Tables 2 and 3 (see :func:`search`)."""
PHYSICAL_READING = Reading(rear_input="delay", peak="abs")
"""The physically corrected model: true wheelbase delay, largest |acceleration|."""


@dataclass(frozen=True)
class StudyResult:
    """Tables 2 and 3 under one reading.

    Attributes
    ----------
    reading : Reading
    castor_deg : ndarray, shape (K,)
    table2 : dict of str to ndarray, shape (K,)
        Peak accelerations of ``z_s``, ``z_v``, ``z_h`` (m/s^2) and ``theta``
        (rad/s^2) as the reading defines the peak.
    table3 : ndarray, shape (K,)
        The rider's r.m.s. acceleration as the reading defines it, m/s^2.
    plain_rms, wk_rms : ndarray, shape (K,)
        The rider's plain and Wk-weighted r.m.s. acceleration over 0-10 s, m/s^2.
    response : Response
        The batch of responses, one per castor angle.
    """

    reading: Reading
    castor_deg: np.ndarray
    table2: dict[str, np.ndarray]
    table3: np.ndarray
    plain_rms: np.ndarray
    wk_rms: np.ndarray
    response: Response

    def relative_errors(self) -> dict[str, np.ndarray]:
        """(ours - printed) / printed for every column of Tables 2 and 3."""
        index = [int(c) for c in self.castor_deg]
        errors = {
            column: self.table2[column] / np.array([TABLE2[c][j] for c in index]) - 1
            for j, column in enumerate(TABLE2_COLUMNS)
        }
        errors["z_h_rms"] = self.table3 / np.array([TABLE3[c] for c in index]) - 1
        return errors


def peak_values(response: Response, coordinate: str, peak: str) -> np.ndarray:
    """Peak acceleration of ``coordinate`` for every batch member, as ``peak`` reads it."""
    if peak == "down":
        return -np.atleast_1d(response.peak("acceleration", coordinate, kind="min").value)
    return np.atleast_1d(response.peak("acceleration", coordinate, kind="abs").value)


def run(reading: Reading = PAPER_READING, castor_deg=CASTOR_DEG) -> StudyResult:
    """Simulate the study (all castor angles in one call) under ``reading``."""
    from motoride.comfort import weighted_rms

    castor = np.asarray(castor_deg, dtype=float)
    response = simulate(reading.model(castor), reading.road(), t_end=T_END, dt=DT)
    table2 = {c: peak_values(response, c, reading.peak) for c in TABLE2_COLUMNS}
    plain = np.atleast_1d(response.rms("acceleration", "z_h"))
    wk = np.atleast_1d(weighted_rms("Wk", response.acceleration["z_h"], DT))
    table3 = plain if reading.rms == "plain" else wk
    return StudyResult(reading, castor, table2, table3, plain, wk, response)


@dataclass(frozen=True)
class Score:
    """How closely one reading reproduces the printed tables."""

    reading: Reading
    table2_max: float
    """Largest |relative difference| over Table 2."""
    table3_max: float
    """Largest |relative difference| over Table 3."""
    columns: dict[str, float]
    """Largest |relative difference| of each column."""

    @property
    def worst(self) -> float:
        return max(self.table2_max, self.table3_max)


def search() -> list[Score]:
    """Every combination of the open points, best first.

    The model-changing axes (seat, rear input, rear reduction) are simulated
    once each; the peak and r.m.s. readings are post-processing of the same
    responses.
    """
    scores = []
    model_axes = ("seat", "rear_input", "rear_reduced")
    for values in itertools.product(*(AXES[a] for a in model_axes)):
        base = Reading(**dict(zip(model_axes, values, strict=True)))
        result = run(base)
        peaks = {
            kind: {c: peak_values(result.response, c, kind) for c in TABLE2_COLUMNS}
            for kind in AXES["peak"]
        }
        for peak, rms in itertools.product(AXES["peak"], AXES["rms"]):
            variant = replace(
                result,
                reading=replace(base, peak=peak, rms=rms),
                table2=peaks[peak],
                table3=result.plain_rms if rms == "plain" else result.wk_rms,
            )
            errors = {k: float(np.abs(v).max()) for k, v in variant.relative_errors().items()}
            scores.append(
                Score(
                    variant.reading,
                    max(errors[c] for c in TABLE2_COLUMNS),
                    errors["z_h_rms"],
                    errors,
                )
            )
    return sorted(scores, key=lambda s: (s.worst, s.table2_max))


def _drives(excitations, inputs):
    """``t -> B_k U_k(t_k)`` of K models, each at its own time: (K,) -> (K, N).

    Every excitation made of input groups without powers of t (a sinusoid, the
    paper's road) in one array expression; any other, model by model.
    """
    groups = [e.groups for e in excitations]
    if all(len(g) == len(groups[0]) and all(x.degree == 0 for x in g) for g in groups):
        taus = np.array([[x.tau for x in g] for g in groups])  # (K, G)
        rates = np.array([[x.rate for x in g] for g in groups], dtype=complex)
        pairs = zip(groups, inputs, strict=True)
        rows = np.array([[B @ x.coeffs[0] for x in g] for g, B in pairs])  # (K, G, N)

        def drive(t):
            sigma = t[:, None] - taus
            on = np.where(sigma >= 0.0, np.exp(rates * np.maximum(sigma, 0.0)), 0.0)
            return np.einsum("kg,kgn->kn", on, rows).real

        return drive
    forcings = [e.forcing(B) for e, B in zip(excitations, inputs, strict=True)]
    return lambda t: np.stack([f(float(time)) for f, time in zip(forcings, t, strict=True)])


def rerun_with_ode45(
    reading: Reading = PAPER_READING, castor_deg=CASTOR_DEG, output: str = "steps"
) -> dict[str, np.ndarray]:
    """Tables 2 and 3 as the paper's integrator would give them: MATLAB ode45 defaults.

    Our model is integrated by :func:`motoride.paper.ode45.ode45` (RelTol 1e-3,
    AbsTol 1e-6), and peaks and r.m.s. are taken from its output samples, not
    from the continuous solution.

    Parameters
    ----------
    output : {"steps", "grid"}
        ``"steps"``: output at the integrator's steps with Refine 4 (``tspan =
        [0 10]``); ``"grid"``: output at the 1 ms grid (``tspan = 0:0.001:10``).

    Returns
    -------
    dict with keys ``z_s``, ``z_v``, ``z_h``, ``theta``, ``z_h_rms``, each of shape (K,)
    """
    from motoride.paper.ode45 import ode45

    castor = np.atleast_1d(np.asarray(castor_deg, dtype=float))
    tspan = np.array([0.0, T_END]) if output == "steps" else np.linspace(0, T_END, 10001)
    road = reading.road()
    bikes = [reading.model(angle) for angle in castor]
    spaces = [bike.state_space() for bike in bikes]
    # The road as the drive path gives it to every solver: each angle's own wheel delays.
    excitations = [drive(bike, road).excitation for bike in bikes]
    A = np.stack([ss.A for ss in spaces])  # (K, N, N)
    forcing = _drives(excitations, [ss.B for ss in spaces])

    def rhs(t, x):
        """x' of every angle at once, each at its own time: (K,), (K, N) -> (K, N)."""
        return np.matmul(A, x[:, :, None])[:, :, 0] + forcing(t)

    # Every angle at once, each with the steps it would take alone.
    runs = ode45(rhs, tspan, np.zeros((castor.size, A.shape[1])))
    rows = []
    for bike, ss, excitation, (t, x) in zip(bikes, spaces, excitations, runs, strict=True):
        C_y, D_y = ss.output("acceleration")
        acc = x @ C_y.T + excitation.U(t) @ D_y.T
        row = {}
        for column in TABLE2_COLUMNS:
            a = acc[:, bike.index(column)]
            row[column] = -a.min() if reading.peak == "down" else np.abs(a).max()
        a_h = acc[:, bike.index("z_h")]
        row["z_h_rms"] = np.sqrt(np.trapezoid(a_h**2, t) / (t[-1] - t[0]))
        rows.append(row)
    return {key: np.array([row[key] for row in rows]) for key in rows[0]}
