"""A quarter car on a progressive (cubic) spring, gravity in V: a non-linear model file.

``motoride.model("examples/progressive_car.py")`` derives it (SymPy) and gives a
NonlinearModel; ``motoride simulate --model examples/progressive_car.py --road bump``.
"""

import sympy as sp

from motoride.derivation import Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols

z_u, z_b = dynamicsymbols("z_u z_b")
xi = dynamicsymbols("xi")
m_b, m_u, k_s, k_3, c_s, k_t, g = sp.symbols("m_b m_u k_s k_3 c_s k_t g", positive=True)
MODEL = Model(
    name="progressive_car",
    title="a quarter car on a progressive spring",
    conventions="displacements up, from the unloaded springs",
    coordinates=(z_u, z_b),
    coordinate_meanings=("wheel, m", "body, m"),
    inputs=(xi,),
    input_meanings=("road, m",),
    input_positions=(0,),
    parameters=(
        Parameter(m_b, "mass", 250.0, "body"),
        Parameter(m_u, "mass", 35.0, "wheel"),
        Parameter(k_s, "stiffness", 20000.0, "spring, linear part"),
        Parameter(k_3, "stiffness", 2.0e6, "spring, cubic part (N/m^3)"),
        Parameter(c_s, "damping", 1500.0, "damper"),
        Parameter(k_t, "stiffness", 180000.0, "tyre"),
        Parameter(g, "acceleration", 9.81, "gravity"),
    ),
    T=(m_b * d(z_b) ** 2 + m_u * d(z_u) ** 2) / 2,
    V=(
        k_s * (z_b - z_u) ** 2 / 2
        + k_3 * (z_b - z_u) ** 4 / 4
        + k_t * (z_u - xi) ** 2 / 2
        + g * (m_b * z_b + m_u * z_u)
    ),
    R=c_s * (d(z_b) - d(z_u)) ** 2 / 2,
    wheels=(Wheel("wheel", z_u, xi, k_t, suspension="spring"),),
    outputs=(Output("deflection", "spring", z_b - z_u, "m", "suspension travel"),),
    occupants=(Occupant("body", z=z_b),),
    nonlinear=True,
)
