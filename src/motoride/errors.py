"""Every error a user can cause, and the one set of argument checks.

Every such error is a :class:`MotorideError`, a ``ValueError``, whose message is
one line in one style::

    <name> = <value> <unit> is not allowed: must be <rule>

(or, for names, ``unknown <thing> <name>: allowed are ...``).  The ``motoride``
command prints that line and exits with status 2.  The subclasses say which
part of motoride refused; catch :class:`MotorideError` for all of them.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable

__all__ = [
    "ComfortError",
    "CriteriaError",
    "EquilibriumError",
    "ExportError",
    "FileError",
    "MetricError",
    "ModelError",
    "MotorideError",
    "OutputError",
    "ParameterError",
    "ResponseError",
    "RoadError",
    "SimulationError",
    "SolverError",
    "SpectralError",
    "StaleModelWarning",
    "StdoutError",
    "StudyError",
    "UntrustedResultError",
    "check_choice",
    "check_integer",
    "check_non_negative",
    "check_positive",
    "check_real",
    "check_vector",
    "optional_import",
    "shown",
]


class MotorideError(ValueError):
    """Bad input from a user: a parameter, a name, a file, an option."""


class ParameterError(MotorideError):
    """A parameter name or value that the model does not allow."""


class ModelError(MotorideError):
    """An unknown model, output or formula, or a model file that does not derive."""


class EquilibriumError(ModelError):
    """A non-linear model with no static equilibrium near its start, or an unstable one."""


class StaleModelWarning(UserWarning):
    """A generated module used while the model file it names has changed since it was derived."""


class OutputError(ModelError):
    """An output name (``<quantity>:<target>``) the model does not have."""


class MetricError(MotorideError):
    """A metric name (``<kind>:<target>``) the model does not have, or a metric that was
    not computed or has no derivative."""


class RoadError(MotorideError):
    """A road or excitation argument that is not allowed."""


class SimulationError(MotorideError):
    """A bad time grid, method, initial state or model/road combination, or a result
    the solver cannot vouch for."""


SolverError = SimulationError
"""The solver's errors are simulation errors (one class, two names)."""


class UntrustedResultError(SimulationError):
    """A result the exact solver cannot vouch for in double precision.

    Attributes
    ----------
    member : int
        The (flat) batch member that failed.
    """

    def __init__(self, message: str, member: int = 0):
        super().__init__(message)
        self.member = member


class ResponseError(MotorideError):
    """An unknown quantity, coordinate or peak kind of a response."""


class ComfortError(MotorideError):
    """An argument of an ISO 2631-1 evaluation that is not allowed."""


class CriteriaError(MotorideError):
    """A model without wheels, or a response that is not the model's."""


class SpectralError(MotorideError):
    """A bad argument of a frequency-domain function."""


class ExportError(MotorideError):
    """A model, target or option of an export (python-control, C, MATLAB, FMU) not allowed."""


class FileError(MotorideError):
    """A file or folder that may not be read or written."""


class StdoutError(FileError):
    """Standard output closed, full or failing: the results cannot be printed."""


class StudyError(MotorideError):
    """A study file or store that is not allowed."""


def shown(value: object, limit: int = 40) -> str:
    """``repr(value)``, shortened to about ``limit`` characters."""
    if isinstance(value, float | int) and not isinstance(value, bool):
        try:
            text = repr(float(value)) if isinstance(value, float) else repr(value)
        except OverflowError:
            text = repr(value)
    else:
        try:
            text = repr(value)
        except Exception:  # noqa: BLE001 - a user's object with a broken repr
            text = f"<{type(value).__name__}>"
    text = text.replace("\n", " ")
    if len(text) > limit:
        text = text[: limit - 3] + "..."
    return text


def _message(name: str, value: object, unit: str, rule: str) -> str:
    shown_value = f"{shown(value)} {unit}".rstrip()
    return f"{name} = {shown_value} is not allowed: must be {rule}"


def check_real(name: str, value: object, unit: str = "", error: type = MotorideError) -> float:
    """``value`` as a finite float, else ``error`` naming ``name``, the value and the rule.

    Python and numpy real scalars (int, float, ``np.int64``, ``np.float32``, ...)
    are numbers; bools, strings, complex numbers and arrays are not.
    """
    rule = "a finite real number"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        import numpy as np

        if not (isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf"):
            raise error(_message(name, value, unit, rule))
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise error(_message(name, value, unit, rule)) from None
    if not math.isfinite(number):
        raise error(_message(name, value, unit, rule))
    return number


def check_positive(name: str, value: object, unit: str = "", error: type = MotorideError) -> float:
    """``value`` as a finite float > 0, else ``error``."""
    number = check_real(name, value, unit, error)
    if not number > 0.0:
        raise error(_message(name, number, unit, "> 0"))
    return number


def check_non_negative(
    name: str, value: object, unit: str = "", error: type = MotorideError
) -> float:
    """``value`` as a finite float >= 0, else ``error``."""
    number = check_real(name, value, unit, error)
    if not number >= 0.0:
        raise error(_message(name, number, unit, ">= 0"))
    return number


def check_integer(
    name: str,
    value: object,
    minimum: int | None = None,
    maximum: int | None = None,
    error: type = MotorideError,
) -> int:
    """``value`` as an int in [minimum, maximum], else ``error``.

    Python and numpy integers are integers; bools and floats are not.
    """
    if minimum is not None and maximum is not None:
        rule = f"an integer from {minimum} to {maximum}"
    elif minimum is not None:
        rule = f"an integer >= {minimum}"
    elif maximum is not None:
        rule = f"an integer <= {maximum}"
    else:
        rule = "an integer"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise error(_message(name, value, "", rule))
    number = int(value)  # type: ignore[arg-type]
    if (minimum is not None and number < minimum) or (maximum is not None and number > maximum):
        raise error(_message(name, value, "", rule))
    return number


def check_choice(name: str, value: object, allowed: Iterable[str], error: type = MotorideError):
    """``value`` if it is one of ``allowed``, else ``error`` listing them."""
    options = tuple(allowed)
    if not isinstance(value, str) or value not in options:
        raise error(_message(name, value, "", "one of " + ", ".join(map(repr, options))))
    return value


def optional_import(module: str, purpose: str, extra: str = "plots"):
    """Import an optional dependency, or raise a one-line error saying how to get it."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise MotorideError(
            f"{purpose} needs {module.split('.')[0]}, which is not installed: "
            f"pip install 'motoride[{extra}]'"
        ) from None


def check_vector(
    name: str,
    value: object,
    unit: str = "",
    error: type = MotorideError,
    *,
    above: float | None = None,
    minimum: float | None = None,
    scalar: bool = False,
):
    """A read-only 1-D float copy of ``value`` with finite entries, else ``error``.

    With ``above`` every entry must be > it, with ``minimum`` >= it; with ``scalar`` a
    number is a vector of one.
    """
    import numpy as np

    try:
        array = np.array(value, dtype=float)
        if scalar:
            array = np.atleast_1d(array)
    except (TypeError, ValueError, OverflowError):
        raise error(_message(name, value, unit, "a 1-D array of finite real numbers")) from None
    if array.ndim != 1 or array.size == 0:
        raise error(
            f"{name} has shape {array.shape}, which is not allowed: must be a non-empty 1-D array"
        )
    rule, bad = "finite", ~np.isfinite(array)
    if above is not None:
        rule, bad = f"finite and > {above:g}", bad | ~(array > above)
    elif minimum is not None:
        rule, bad = f"finite and >= {minimum:g}", bad | ~(array >= minimum)
    where = np.flatnonzero(bad)
    if where.size:
        k = int(where[0])
        raise error(_message(f"{name}[{k}]", float(array[k]), unit, rule))
    array.setflags(write=False)
    return array


def check_increasing(name: str, array, unit: str = "", error: type = MotorideError) -> None:
    """Raise ``error`` unless the 1-D ``array`` is strictly increasing."""
    import numpy as np

    bad = np.flatnonzero(np.diff(array) <= 0.0)
    if bad.size:
        k = int(bad[0]) + 1
        raise error(
            _message(
                f"{name}[{k}]",
                float(array[k]),
                unit,
                f"greater than {name}[{k - 1}] = {float(array[k - 1])!r} ({name} strictly "
                "increasing)",
            )
        )


def check_array(
    name: str,
    value: object,
    unit: str = "",
    error: type = MotorideError,
    *,
    minimum: float | None = None,
    samples: int = 0,
):
    """``value`` as a float array of finite real numbers, else ``error``.

    Parameters
    ----------
    minimum
        If given, every entry must be >= it.
    samples
        Least length of the last axis (0: any shape, scalars too).
    """
    import numpy as np

    rule = "real numbers" if minimum is None else f"real numbers >= {minimum:g}"
    if isinstance(value, str | bytes) or np.iscomplexobj(value):
        raise error(f"{name} = {shown(value)} is not allowed: must be {rule}")
    try:
        with np.errstate(over="ignore"):
            array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError, RecursionError):
        raise error(f"{name} = {shown(value)} is not allowed: must be {rule}") from None
    if samples and (array.ndim == 0 or array.shape[-1] < samples):
        raise error(
            f"{name} has shape {array.shape}, which is not allowed: its last (time) axis needs "
            f"at least {samples} sample{'s' if samples > 1 else ''}"
        )
    bad = ~np.isfinite(array)
    if minimum is not None:
        bad |= array < minimum
    if np.any(bad):
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        where = f"{name}[{', '.join(map(str, index))}]" if index else name
        raise error(
            _message(
                where,
                float(array[index]),
                unit,
                f"finite{'' if minimum is None else f' and >= {minimum:g}'}",
            )
        )
    return array
