"""The one way to make a model from a name: a shipped model, a generated module or a
model file, linear or non-linear, with its parameters set.

A model of one parameter set is made once and shared (a model never changes); arrays
of parameter values make a batch.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from motoride.models import linear, nonlinear
from motoride.models.linear import LinearModel
from motoride.models.loading import generated_module
from motoride.models.nonlinear import NonlinearModel, is_nonlinear

__all__ = ["model"]


def model(
    name: str | os.PathLike = "motorcycle",
    params: Mapping[str, object] | str | Path | None = None,
    **overrides: object,
) -> LinearModel | NonlinearModel:
    """Make a model with its parameters set: a :class:`NonlinearModel` for a non-linear
    module (``KIND = "nonlinear"``), else a :class:`LinearModel`.

    Parameters
    ----------
    name
        A shipped model (``motorcycle``, the default, ``half_car``,
        ``quarter_car``, ... of :data:`motoride.generated.MODELS`), the path of
        a module ``motoride derive`` wrote, or the path of a model file.
    params
        Parameter values: a mapping of name to value, or the path of a TOML file
        of ``name = value`` lines.  Missing names take their defaults.
    **overrides
        Parameter values that take precedence over ``params``, e.g.
        ``castor_deg=31``.  Arrays broadcast into a batch of models.

    Raises
    ------
    ModelError
        For an unknown model name or a model file that does not derive.
    ParameterError
        For an unknown parameter or a value it does not allow (a non-number, a
        non-finite value, a non-positive mass, inertia, stiffness or length, a
        negative damping, a castor angle outside [0, 90) degrees).

    Examples
    --------
    >>> import motoride
    >>> bike = motoride.model(castor_deg=31)
    >>> bike.M.shape
    (6, 6)
    """
    module = generated_module(name)
    make = nonlinear.of_module if is_nonlinear(module) else linear.of_module
    return make(module, os.fspath(name), params, overrides)
