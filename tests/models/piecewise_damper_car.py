"""Quarter car whose damper has bump and rebound coefficients and a blow-off knee.

Displacements positive upwards from static equilibrium; the suspension's deflection
``z_s - z_us`` is positive in extension, so the damper is in bump while it falls.
"""

import sympy as sp

from motoride.derivation import Damper, Model, Output, Parameter, Wheel, d, dynamicsymbols

z_us, z_s = dynamicsymbols("z_us z_s")
xi = dynamicsymbols("xi")
m_s, m_u, k_s, c_s, k_t = sp.symbols("m_s m_u k_s c_s k_t", positive=True)
c_b, c_r, v_k, c_bb, c_rb = sp.symbols("c_b c_r v_k c_bb c_rb", positive=True)

MODEL = Model(
    name="piecewise_damper_car",
    title="quarter car with a bump/rebound damper and a blow-off knee",
    source="tests",
    conventions=__doc__,
    coordinates=(z_us, z_s),
    coordinate_meanings=("wheel, m", "body, m"),
    inputs=(xi,),
    input_meanings=("road height, m",),
    input_positions=(sp.Integer(0),),
    parameters=(
        Parameter(m_s, "mass", 96.0, "body"),
        Parameter(m_u, "mass", 20.0, "wheel"),
        Parameter(k_s, "stiffness", 30000.0, "suspension spring"),
        Parameter(c_s, "damping", 1490.0, "damper, linear coefficient"),
        Parameter(k_t, "stiffness", 141000.0, "tyre"),
        Parameter(c_b, "damping", 1490.0, "damper in bump"),
        Parameter(c_r, "damping", 1490.0, "damper in rebound"),
        Parameter(v_k, "speed", 0.1, "blow-off knee"),
        Parameter(c_bb, "damping", 1490.0, "bump slope beyond the knee"),
        Parameter(c_rb, "damping", 1490.0, "rebound slope beyond the knee"),
    ),
    T=(m_s * d(z_s) ** 2 + m_u * d(z_us) ** 2) / 2,
    V=(k_s * (z_s - z_us) ** 2 + k_t * (z_us - xi) ** 2) / 2,
    R=c_s * (d(z_s) - d(z_us)) ** 2 / 2,
    wheels=(Wheel("wheel", z_us, xi, k_t, suspension="suspension"),),
    dampers=(Damper("suspension", c_s, c_b, c_r, v_k, c_bb, c_rb),),
    outputs=(Output("deflection", "suspension", z_s - z_us, "m", "extension positive"),),
    gravity=m_s * z_s + m_u * z_us,
)
