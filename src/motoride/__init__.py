"""motoride: ride models of vehicles, derived from their energies, simulated exactly.

>>> import motoride
>>> bike = motoride.model(castor_deg=31)   # the paper's motorcycle, Table 1 values
>>> bike.n, len(bike.inputs), [w.name for w in bike.wheels]
(6, 2, ['front', 'rear'])

Importing motoride loads numpy only; SciPy is loaded when a function needs it
and SymPy only to derive a model (``motoride derive``, ``make derive``).
"""

from motoride.errors import (
    ComfortError,
    CriteriaError,
    FileError,
    ModelError,
    MotorideError,
    ParameterError,
    ResponseError,
    RoadError,
    SimulationError,
    SolverError,
    SpectralError,
    StudyError,
)
from motoride.generated import MODELS
from motoride.linear_model import LinearModel, StateSpace, model
from motoride.parameters import ParameterSpec, rear_equivalent
from motoride.response import Peak, Response
from motoride.roads import Bump, Profile, Sine
from motoride.simulation import simulate

__version__ = "0.2.0"


def optimize(study):
    """Solve the ``[optimize]`` problem of a study file (see :mod:`motoride.optimization`)."""
    from motoride.optimization import optimize as solve

    return solve(study)


__all__ = [
    "MODELS",
    "Bump",
    "ComfortError",
    "CriteriaError",
    "FileError",
    "LinearModel",
    "ModelError",
    "MotorideError",
    "ParameterError",
    "ParameterSpec",
    "Peak",
    "Profile",
    "Response",
    "ResponseError",
    "RoadError",
    "SimulationError",
    "Sine",
    "SolverError",
    "SpectralError",
    "StateSpace",
    "StudyError",
    "model",
    "optimize",
    "rear_equivalent",
    "simulate",
]
