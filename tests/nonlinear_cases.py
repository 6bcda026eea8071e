"""Non-linear model files the non-linear tests share, and one way to derive them.

Each text is a model file; :func:`derived` writes it to a folder, derives it in this
process (as ``motoride derive`` would, without the child process) and returns the
loaded :class:`~motoride.models.nonlinear.NonlinearModel`'s path and the Model.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

HEADER = """\
import sympy as sp
from motoride.derivation import Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols
"""

CART_PENDULUM = (
    HEADER
    + """
z, th = dynamicsymbols("z th")
xi = dynamicsymbols("xi")
m_c, m_p, l, k, k_3, c, c_th, k_t, g = sp.symbols(
    "m_c m_p l k k_3 c c_th k_t g", positive=True
)
x_p = l * sp.sin(th)
y_p = z - l * sp.cos(th)
MODEL = Model(
    name="cart_pendulum",
    title="a pendulum hung from a sprung body",
    conventions="z up from the unloaded spring; th from hanging straight down",
    coordinates=(z, th),
    coordinate_meanings=("body height, m", "pendulum angle, rad"),
    inputs=(xi,),
    input_meanings=("road height, m",),
    input_positions=(0,),
    rotations=(th,),
    parameters=(
        Parameter(m_c, "mass", 40.0, "body"),
        Parameter(m_p, "mass", 5.0, "bob"),
        Parameter(l, "length", 0.4, "pendulum length"),
        Parameter(k, "stiffness", 3.0e4, "spring"),
        Parameter(k_3, "stiffness", 1.0e6, "cubic spring"),
        Parameter(c, "damping", 300.0, "damper"),
        Parameter(c_th, "damping", 2.0, "pivot damping"),
        Parameter(k_t, "stiffness", 2.0e5, "tyre"),
        Parameter(g, "acceleration", 9.81, "gravity"),
    ),
    T=m_c * d(z) ** 2 / 2 + m_p * (d(x_p) ** 2 + d(y_p) ** 2) / 2,
    V=k * z**2 / 2 + k_3 * z**4 / 4 + k_t * (z - xi) ** 2 / 2 + g * (m_c * z + m_p * y_p),
    R=c * (d(z) - d(xi)) ** 2 / 2 + c_th * d(th) ** 2 / 2,
    wheels=(Wheel("wheel", z, xi, k_t),),
    outputs=(Output("deflection", "spring", z, "m", "spring travel"),),
    occupants=(Occupant("body", z=z),),
    nonlinear=True,
)
"""
)

PENDULUM = (
    HEADER
    + """
th = dynamicsymbols("th")
xi = dynamicsymbols("xi")
I_p, m, l, g = sp.symbols("I_p m l g", positive=True)
MODEL = Model(
    name="pitch_pendulum",
    title="a body pitching about a pivot above its centre of mass",
    conventions="th from hanging straight down",
    coordinates=(th,),
    coordinate_meanings=("pitch, rad",),
    inputs=(xi,),
    input_meanings=("a road input that does not act",),
    input_positions=(0,),
    rotations=(th,),
    parameters=(
        Parameter(I_p, "inertia", 12.0, "inertia about the pivot"),
        Parameter(m, "mass", 30.0, "mass"),
        Parameter(l, "length", 0.25, "pivot to centre of mass"),
        Parameter(g, "acceleration", 9.81, "gravity"),
    ),
    T=I_p * d(th) ** 2 / 2,
    V=m * g * l * (1 - sp.cos(th)),
    R=sp.Integer(0),
    nonlinear=True,
)
"""
)

PROGRESSIVE = (Path(__file__).parents[1] / "examples" / "progressive_car.py").read_text("utf-8")
"""The quarter car on a progressive spring: the example model file itself, so that the
example is what the tests derive and simulate."""

QUADRATIC = """\
import sympy as sp
from motoride.derivation import Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols

z_u, z_b = dynamicsymbols("z_u z_b")
xi = dynamicsymbols("xi")
m_b, m_u, k_s, c_s, k_t, c_t, g = sp.symbols("m_b m_u k_s c_s k_t c_t g", positive=True)
MODEL = Model(
    name="{name}",
    title="a quadratic quarter car",
    conventions="displacements up",
    coordinates=(z_u, z_b),
    coordinate_meanings=("wheel, m", "body, m"),
    inputs=(xi,),
    input_meanings=("road, m",),
    input_positions=(0,),
    parameters=(
        Parameter(m_b, "mass", 250.0, "body"),
        Parameter(m_u, "mass", 35.0, "wheel"),
        Parameter(k_s, "stiffness", 20000.0, "suspension"),
        Parameter(c_s, "damping", 1500.0, "damper"),
        Parameter(k_t, "stiffness", 180000.0, "tyre"),
        Parameter(c_t, "damping", 150.0, "tyre damping"),
        {extra}
    ),
    T=(m_b * d(z_b) ** 2 + m_u * d(z_u) ** 2) / 2,
    V=(k_s * (z_b - z_u) ** 2 + k_t * (z_u - xi) ** 2) / 2{gravity_in_v},
    R=(c_s * (d(z_b) - d(z_u)) ** 2 + c_t * (d(z_u) - d(xi)) ** 2) / 2,
    wheels=(Wheel("wheel", z_u, xi, k_t, c_t, suspension="spring"),),
    outputs=(Output("deflection", "spring", z_b - z_u, "m", "suspension travel"),),
    occupants=(Occupant("body", z=z_b),),
    {kind}
)
"""


def quadratic(nonlinear: bool) -> str:
    """The quadratic quarter car, as a linear model file (gravity declared) or as a
    non-linear one (gravity in V)."""
    if nonlinear:
        return QUADRATIC.format(
            name="quadratic_nl",
            extra='Parameter(g, "acceleration", 9.81, "gravity"),',
            gravity_in_v=" + g * (m_b * z_b + m_u * z_u)",
            kind="nonlinear=True,",
        )
    return QUADRATIC.format(
        name="quadratic_lin", extra="", gravity_in_v="", kind="gravity=m_b * z_b + m_u * z_u,"
    )


def model_of(text: str, folder: Path):
    """The ``Model`` a model file's text declares (written to ``folder``)."""
    from motoride.derivation.codegen import load_file

    name = text.split('name="', 1)[1].split('"', 1)[0]
    path = folder / f"{name}.py"
    path.write_text(textwrap.dedent(text))
    return load_file(path), path


def derived(text: str, folder: Path) -> tuple[str, object]:
    """Derive a model file's text in this process: the generated module's path (which
    ``motoride.model`` loads) and the Model."""
    from motoride.derivation.nonlinear import generate

    model, path = model_of(text, folder)
    result = generate(model, path.name, path.read_bytes())
    module = folder / f"{model.name}_generated.py"
    module.write_text(result.module)
    return str(module), model
