"""motoride: ride models of vehicles, derived from their energies, simulated exactly.

>>> import motoride
>>> bike = motoride.model(castor_deg=31)   # the paper's motorcycle, Table 1 values
>>> bike.n, len(bike.inputs), [w.name for w in bike.wheels]
(6, 2, ['front', 'rear'])

Importing motoride loads only its error classes and the names of its models;
numpy is loaded with the first name that needs it (``motoride.model``,
``motoride.simulate``, ...), SciPy when a function needs it, and SymPy only to
derive a model (``motoride derive``, ``make derive``).  Its rooms are attributes too,
imported on first use: ``motoride.plots.contact(response)`` needs no ``import
motoride.plots`` first (and matplotlib is loaded only when a figure is drawn).
"""

import importlib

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

__version__ = "0.2.0"

# Each public name that needs numpy, and the module that defines it (loaded on first use).
_DEFINED_IN = {
    "LinearModel": "motoride.models.linear",
    "StateSpace": "motoride.models.linear",
    "model": "motoride.models.make",
    "NonlinearModel": "motoride.models.nonlinear",
    "ParameterSpec": "motoride.models.parameters",
    "rear_equivalent": "motoride.models.parameters",
    "Peak": "motoride.simulation.response",
    "Response": "motoride.simulation.response",
    "Bump": "motoride.roads",
    "Profile": "motoride.roads",
    "Sine": "motoride.roads",
    "simulate": "motoride.simulation",
}


# The rooms a user reaches as attributes (``motoride.plots.contact(r)``), each imported on
# first access; none of them imports matplotlib, SciPy or SymPy on import.  No room may reach
# another through this face (each imports what it needs by name), so it closes no cycle.
_ROOMS = (
    "comfort",
    "design",
    "export",
    "files",
    "models",
    "paper",
    "plots",
    "roads",
    "simulation",
    "solve",
    "spectral",
    "study",
)


def __getattr__(name: str):
    if name in _ROOMS:
        value = importlib.import_module(f"motoride.{name}")
        globals()[name] = value
        return value
    module = _DEFINED_IN.get(name)
    if module is None:
        raise AttributeError(f"module 'motoride' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # the next look-up is an ordinary one
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_DEFINED_IN) | set(_ROOMS))


def optimize(study):
    """Solve the ``[optimize]`` problem of a study file (see :mod:`motoride.design.optimum`)."""
    from motoride.design.optimum import optimize as solve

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
    "NonlinearModel",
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
