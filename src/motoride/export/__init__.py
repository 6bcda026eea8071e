"""Taking a model elsewhere: python-control and SciPy systems, C, MATLAB/Octave, FMU.

:func:`to_control` and :func:`to_scipy` give a model's state-space system with
every signal named (:mod:`.systems`); :func:`write_system` saves one as an ``.npz``
of its numbers and names; :func:`write_code` writes the C or MATLAB/Octave code of
a model, derived again from its model file (:mod:`.code`); :func:`write_fmu` an
FMU (:mod:`.fmu`).  ``motoride export`` is each of them from the command line.
"""

from motoride.export.code import CODE_TARGETS, EXPORTS, model_file, write_code
from motoride.export.fmu import write_fmu
from motoride.export.saved import read_system, write_system
from motoride.export.systems import (
    INPUTS,
    PADE_ORDER,
    NamedSystem,
    ScipySystem,
    pade,
    system,
    to_control,
    to_scipy,
)

__all__ = [
    "CODE_TARGETS",
    "EXPORTS",
    "INPUTS",
    "PADE_ORDER",
    "NamedSystem",
    "ScipySystem",
    "model_file",
    "pade",
    "read_system",
    "system",
    "to_control",
    "to_scipy",
    "write_code",
    "write_fmu",
    "write_system",
]
