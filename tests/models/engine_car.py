"""A wheel, a body, an engine on its mounts and a seated driver (4 degrees of freedom).

Displacements positive upwards from static equilibrium.
"""

import sympy as sp

from motoride.derivation import Model, Occupant, Output, Parameter, Stop, Wheel, d, dynamicsymbols

z_w, z_b, z_e, z_d = dynamicsymbols("z_w z_b z_e z_d")
xi = dynamicsymbols("xi")
m_w, m_b, m_e, m_d, k_t, c_t, k_s, c_s, k_e, c_e, k_d, c_d, g_b, k_b = sp.symbols(
    "m_w m_b m_e m_d k_t c_t k_s c_s k_e c_e k_d c_d g_b k_b", positive=True
)

MODEL = Model(
    name="engine_car",
    title="4-DOF quarter car with an engine on mounts and a seated driver",
    source="a test model",
    conventions=__doc__,
    coordinates=(z_w, z_b, z_e, z_d),
    coordinate_meanings=("wheel, m", "body, m", "engine, m", "driver, m"),
    inputs=(xi,),
    input_meanings=("road height under the tyre, m",),
    input_positions=(sp.Integer(0),),
    stops=(Stop("suspension", "bump", g_b, k_b, "rubber bump stop"),),
    parameters=(
        Parameter(g_b, "length", 0.03, "bump stop gap"),
        Parameter(k_b, "stiffness", 2e5, "bump stop stiffness"),
        Parameter(m_w, "mass", 35.0, "wheel mass"),
        Parameter(m_b, "mass", 260.0, "body mass"),
        Parameter(m_e, "mass", 120.0, "engine mass"),
        Parameter(m_d, "mass", 75.0, "driver mass"),
        Parameter(k_t, "stiffness", 180000.0, "tyre stiffness"),
        Parameter(c_t, "damping", 50.0, "tyre damping"),
        Parameter(k_s, "stiffness", 24000.0, "suspension stiffness"),
        Parameter(c_s, "damping", 1600.0, "suspension damping"),
        Parameter(k_e, "stiffness", 90000.0, "engine mount stiffness"),
        Parameter(c_e, "damping", 700.0, "engine mount damping"),
        Parameter(k_d, "stiffness", 45000.0, "seat stiffness"),
        Parameter(c_d, "damping", 900.0, "seat damping"),
    ),
    T=(m_w * d(z_w) ** 2 + m_b * d(z_b) ** 2 + m_e * d(z_e) ** 2 + m_d * d(z_d) ** 2) / 2,
    V=(
        k_t * (z_w - xi) ** 2
        + k_s * (z_b - z_w) ** 2
        + k_e * (z_e - z_b) ** 2
        + k_d * (z_d - z_b) ** 2
    )
    / 2,
    R=(
        c_t * (d(z_w) - d(xi)) ** 2
        + c_s * (d(z_b) - d(z_w)) ** 2
        + c_e * (d(z_e) - d(z_b)) ** 2
        + c_d * (d(z_d) - d(z_b)) ** 2
    )
    / 2,
    wheels=(Wheel("wheel", z_w, xi, k_t, c_t, suspension="suspension", meaning="the wheel"),),
    outputs=(
        Output(
            "deflection",
            "suspension",
            z_b - z_w,
            "m",
            "suspension deflection, m, positive in extension",
        ),
    ),
    occupants=(Occupant("driver", z=z_d, meaning="the driver on the seat"),),
    mode_names={z_w: "wheel hop", z_b: "bounce", z_e: "engine", z_d: "driver"},
    gravity=m_w * z_w + m_b * z_b + m_e * z_e + m_d * z_d,
)
