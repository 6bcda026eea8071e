"""Half car (or motorcycle without seat and rider): body bounce and pitch, two wheels.

Sign conventions
----------------
* Every vertical displacement is positive upwards, from static equilibrium
  (no preload, no gravity in the equations).
* ``theta`` is the body's pitch, positive nose up: a point of the body at
  signed distance x ahead of the centre of mass moves ``z_s + x*theta``.  The
  front suspension acts at x = +a, the rear at x = -b.

Defaults: the castor-angle paper's motorcycle (Table 1) with its seat and
rider removed; the front suspension's vertical values are Table 1's fork
values k_1, c_1 taken as vertical (castor angle 0).
"""

import sympy as sp

from motoride.derivation import Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols

z_usf, z_usr, z_s, theta = dynamicsymbols("z_usf z_usr z_s theta")
xi_f, xi_r = dynamicsymbols("xi_f xi_r")
m_usf, m_usr, m_s, I_yg, k_sf, c_sf, k_sr, c_sr, a, b = sp.symbols(
    "m_usf m_usr m_s I_yg k_sf c_sf k_sr c_sr a b", positive=True
)
k_tf, k_tr, c_tf, c_tr = sp.symbols("k_tf k_tr c_tf c_tr", positive=True)


front_mount = z_s + a * theta
rear_mount = z_s - b * theta

MODEL = Model(
    name="half_car",
    title="4-DOF half car: body bounce and pitch, front and rear wheel hop",
    source="textbook half car; defaults from the castor-angle paper's Table 1",
    conventions=__doc__,
    coordinates=(z_usf, z_usr, z_s, theta),
    coordinate_meanings=(
        "front unsprung mass (wheel centre) vertical displacement, m",
        "rear unsprung mass (wheel centre) vertical displacement, m",
        "body centre of mass vertical displacement (bounce), m",
        "body pitch angle, positive nose up, rad",
    ),
    inputs=(xi_f, xi_r),
    input_meanings=("road height under the front tyre, m", "road height under the rear tyre, m"),
    input_positions=(a, -b),
    parameters=(
        Parameter(m_usf, "mass", 18.0, "front unsprung mass (Table 1)"),
        Parameter(m_usr, "mass", 20.0, "rear unsprung mass (Table 1)"),
        Parameter(m_s, "mass", 192.0, "sprung mass (Table 1)"),
        Parameter(I_yg, "inertia", 63.125, "body pitch moment of inertia (Table 1)"),
        Parameter(k_sf, "stiffness", 18000.0, "front suspension vertical stiffness (Table 1 k_1)"),
        Parameter(c_sf, "damping", 800.0, "front suspension vertical damping (Table 1 c_1)"),
        Parameter(k_sr, "stiffness", 30000.0, "rear suspension vertical stiffness (Table 1)"),
        Parameter(c_sr, "damping", 1490.0, "rear suspension vertical damping (Table 1)"),
        Parameter(a, "length", 0.755, "centre of mass to front axle (Table 1)"),
        Parameter(b, "length", 0.755, "centre of mass to rear axle (Table 1)"),
        Parameter(k_tf, "stiffness", 130000.0, "front tyre stiffness (Table 1)"),
        Parameter(k_tr, "stiffness", 141000.0, "rear tyre stiffness (Table 1)"),
        Parameter(c_tf, "damping", 0.0, "front tyre damping (0, as the paper assumes)"),
        Parameter(c_tr, "damping", 0.0, "rear tyre damping (0, as the paper assumes)"),
    ),
    T=(m_usf * d(z_usf) ** 2 + m_usr * d(z_usr) ** 2 + m_s * d(z_s) ** 2 + I_yg * d(theta) ** 2)
    / 2,
    V=(
        k_tf * (z_usf - xi_f) ** 2
        + k_tr * (z_usr - xi_r) ** 2
        + k_sf * (front_mount - z_usf) ** 2
        + k_sr * (rear_mount - z_usr) ** 2
    )
    / 2,
    R=(
        c_tf * (d(z_usf) - d(xi_f)) ** 2
        + c_tr * (d(z_usr) - d(xi_r)) ** 2
        + c_sf * (d(front_mount) - d(z_usf)) ** 2
        + c_sr * (d(rear_mount) - d(z_usr)) ** 2
    )
    / 2,
    rotations=(theta,),
    wheels=(
        Wheel("front", z_usf, xi_f, k_tf, c_tf, suspension="front", meaning="front wheel"),
        Wheel("rear", z_usr, xi_r, k_tr, c_tr, suspension="rear", meaning="rear wheel"),
    ),
    outputs=(
        Output(
            "deflection",
            "front",
            front_mount - z_usf,
            "m",
            "front suspension deflection (vertical), m, positive in extension",
        ),
        Output(
            "deflection",
            "rear",
            rear_mount - z_usr,
            "m",
            "rear suspension deflection (vertical), m, positive in extension",
        ),
    ),
    occupants=(
        Occupant("body", z=z_s, r_y=theta, meaning="the body at its centre of mass (no seat)"),
    ),
    mode_names={
        z_s: "bounce",
        theta: "pitch",
        z_usf: "front wheel hop",
        z_usr: "rear wheel hop",
    },
    gravity=m_usf * z_usf + m_usr * z_usr + m_s * z_s,
)
