"""Quarter car whose suspension spring is preloaded and tops out at full extension.

Displacements positive upwards from static equilibrium; the suspension's deflection
``z_s - z_us`` is positive in extension, so it tops out above its gap.
"""

import sympy as sp

from motoride.derivation import Model, Output, Parameter, PreloadSpring, Wheel, d, dynamicsymbols

z_us, z_s = dynamicsymbols("z_us z_s")
xi = dynamicsymbols("xi")
m_s, m_u, k_s, c_s, k_t = sp.symbols("m_s m_u k_s c_s k_t", positive=True)
F_p, k_top = sp.symbols("F_p k_top", positive=True)

MODEL = Model(
    name="preload_spring_car",
    title="quarter car with a preloaded spring that tops out",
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
        Parameter(F_p, "force", 600.0, "preload at full extension"),
        Parameter(k_top, "stiffness", 300000.0, "top-out"),
    ),
    T=(m_s * d(z_s) ** 2 + m_u * d(z_us) ** 2) / 2,
    V=(k_s * (z_s - z_us) ** 2 + k_t * (z_us - xi) ** 2) / 2,
    R=c_s * (d(z_s) - d(z_us)) ** 2 / 2,
    wheels=(Wheel("wheel", z_us, xi, k_t, suspension="suspension"),),
    springs=(PreloadSpring("suspension", k_s, F_p, k_top),),
    outputs=(Output("deflection", "suspension", z_s - z_us, "m", "extension positive"),),
    gravity=m_s * z_s + m_u * z_us,
)
