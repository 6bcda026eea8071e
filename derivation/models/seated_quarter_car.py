"""Quarter car carrying a seated occupant: wheel, body and occupant in a chain (3 DOF).

Sign conventions
----------------
* Every displacement is positive upwards, from static equilibrium.
* The wheel ``z_w`` stands on the road ``xi`` through the tyre (k_t, c_t);
  the body ``z_b`` on the wheel through the suspension (k_s, c_s); the
  occupant ``z_o`` on the body through the seat cushion (k_o, c_o), the
  occupant and the seat's moving mass lumped into one mass m_o.

Unlike the other shipped models the occupant sits on a single-wheel model, so
comfort, suspension travel, tyre load and seat travel all come from one chain.

Defaults: the rear end of the castor-angle paper's motorcycle (Table 1: 96 kg
rear share of the sprung mass, 20 kg wheel, 30 kN/m and 1490 N s/m
suspension, 141 kN/m tyre) with the paper's rider and seat lumped: m_o = 75 kg
(70 kg rider and 5 kg seat) on the seat spring and the rider's own spring in
series, k_o = 15000 * 390000 / (15000 + 390000) = 14444 N/m, and the seat's
damping c_o = 200 N s/m.
"""

import sympy as sp

from motoride.derivation import Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols

z_w, z_b, z_o = dynamicsymbols("z_w z_b z_o")
xi = dynamicsymbols("xi")
m_w, m_b, m_o = sp.symbols("m_w m_b m_o", positive=True)
k_t, c_t, k_s, c_s, k_o, c_o = sp.symbols("k_t c_t k_s c_s k_o c_o", positive=True)

MODEL = Model(
    name="seated_quarter_car",
    title="3-DOF quarter car with a seated occupant: wheel, body, occupant on a cushion",
    source="textbook quarter car with a lumped occupant; defaults from the castor-angle "
    "paper's Table 1 (rear end, seat and rider lumped)",
    conventions=__doc__,
    coordinates=(z_w, z_b, z_o),
    coordinate_meanings=(
        "wheel (unsprung mass) vertical displacement, m",
        "body (sprung mass) vertical displacement, m",
        "occupant (with the seat's moving mass) vertical displacement, m",
    ),
    inputs=(xi,),
    input_meanings=("road height under the tyre, m",),
    input_positions=(sp.Integer(0),),
    parameters=(
        Parameter(m_w, "mass", 20.0, "wheel mass (Table 1, rear unsprung mass)"),
        Parameter(m_b, "mass", 96.0, "body mass (rear share of Table 1's 192 kg)"),
        Parameter(m_o, "mass", 75.0, "occupant and seat mass (Table 1: 70 kg rider, 5 kg seat)"),
        Parameter(k_t, "stiffness", 141000.0, "tyre stiffness (Table 1, rear)"),
        Parameter(c_t, "damping", 0.0, "tyre damping (0, as the paper assumes)"),
        Parameter(k_s, "stiffness", 30000.0, "suspension stiffness (Table 1, rear)"),
        Parameter(c_s, "damping", 1490.0, "suspension damping (Table 1, rear)"),
        Parameter(
            k_o,
            "stiffness",
            15000.0 * 390000.0 / 405000.0,
            "cushion and occupant stiffness (Table 1's seat and rider springs in series)",
        ),
        Parameter(c_o, "damping", 200.0, "cushion damping (Table 1, seat)"),
    ),
    T=(m_w * d(z_w) ** 2 + m_b * d(z_b) ** 2 + m_o * d(z_o) ** 2) / 2,
    V=(k_t * (z_w - xi) ** 2 + k_s * (z_b - z_w) ** 2 + k_o * (z_o - z_b) ** 2) / 2,
    R=(c_t * (d(z_w) - d(xi)) ** 2 + c_s * (d(z_b) - d(z_w)) ** 2 + c_o * (d(z_o) - d(z_b)) ** 2)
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
        Output(
            "deflection",
            "seat",
            z_o - z_b,
            "m",
            "seat cushion deflection (occupant over body), m, positive in extension",
        ),
        Output(
            "force",
            "seat",
            k_o * (z_b - z_o) + c_o * (d(z_b) - d(z_o)),
            "N",
            "dynamic force the cushion puts on the occupant, N, positive upwards",
        ),
    ),
    occupants=(Occupant("occupant", z=z_o, meaning="the occupant on the seat cushion"),),
    mode_names={z_w: "wheel hop", z_b: "bounce", z_o: "occupant"},
    gravity=m_w * z_w + m_b * z_b + m_o * z_o,
)
