"""Quarter car: one sprung and one unsprung mass on a tyre (2 degrees of freedom).

Sign conventions
----------------
* Both displacements are positive upwards, from static equilibrium (no
  preload, no gravity in the equations).
* The road height ``xi`` under the tyre is the only input.

Defaults: the rear end of the paper's motorcycle (Table 1 of the castor-angle
paper): the rear share of the sprung mass, m_s = 192 kg * a/(a+b) = 96 kg with
a = b = 0.755 m, the rear unsprung mass, suspension and tyre.
"""

import sympy as sp

from motoride.derivation import Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols

z_us, z_s = dynamicsymbols("z_us z_s")
xi = dynamicsymbols("xi")
m_s, m_u, k_s, c_s, k_t, c_t = sp.symbols("m_s m_u k_s c_s k_t c_t", positive=True)

MODEL = Model(
    name="quarter_car",
    title="2-DOF quarter car: sprung mass on a suspension, unsprung mass on a tyre",
    source="textbook quarter car; defaults from the castor-angle paper's Table 1 (rear end)",
    conventions=__doc__,
    coordinates=(z_us, z_s),
    coordinate_meanings=(
        "unsprung mass (wheel centre) vertical displacement, m",
        "sprung mass vertical displacement, m",
    ),
    inputs=(xi,),
    input_meanings=("road height under the tyre, m",),
    input_positions=(sp.Integer(0),),
    parameters=(
        Parameter(m_s, "mass", 96.0, "sprung mass (rear share of Table 1's 192 kg)"),
        Parameter(m_u, "mass", 20.0, "unsprung mass (Table 1, rear)"),
        Parameter(k_s, "stiffness", 30000.0, "suspension stiffness (Table 1, rear)"),
        Parameter(c_s, "damping", 1490.0, "suspension damping (Table 1, rear)"),
        Parameter(k_t, "stiffness", 141000.0, "tyre stiffness (Table 1, rear)"),
        Parameter(c_t, "damping", 0.0, "tyre damping (0, as the paper assumes)"),
    ),
    T=(m_s * d(z_s) ** 2 + m_u * d(z_us) ** 2) / 2,
    V=(k_s * (z_s - z_us) ** 2 + k_t * (z_us - xi) ** 2) / 2,
    R=(c_s * (d(z_s) - d(z_us)) ** 2 + c_t * (d(z_us) - d(xi)) ** 2) / 2,
    wheels=(Wheel("wheel", z_us, xi, k_t, c_t, suspension="suspension", meaning="the wheel"),),
    outputs=(
        Output(
            "deflection",
            "suspension",
            z_s - z_us,
            "m",
            "suspension deflection, m, positive in extension",
        ),
    ),
    occupants=(Occupant("body", z=z_s, meaning="the sprung mass (no seat modelled)"),),
    mode_names={z_s: "bounce", z_us: "wheel hop"},
    gravity=m_s * z_s + m_u * z_us,
)
