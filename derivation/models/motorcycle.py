"""The paper's 6-degree-of-freedom in-plane motorcycle with seat and rider.

Source: "Numerical study of the vibrational behaviour of a motorcycle at
different castor angle", eqs. (1), (5), (7)-(9) and Table 1
(``shared/paper/castor-angle-paper.md``).

Sign conventions (used everywhere in motoride)
-----------------------------------------------
* Every vertical displacement is positive upwards, measured from static
  equilibrium (no preload, no gravity in the equations).
* ``theta`` is the pitch of the sprung body, positive nose up: a point of the
  body at signed distance x ahead of the centre of mass moves ``z_s + x*theta``.
  The front suspension acts at x = +a, the rear at x = -b, the seat at
  x = ``x_v``.
* The seat's signed position ``x_v`` defaults to -0.25 m, i.e. 0.25 m *behind*
  the centre of mass.  That is where the printed matrices (16) put it: their
  row for z_v carries +l c_v in the theta column, which with the front
  suspension's -a c_sf in row z_usf (nose up positive) means a seat at -l.
  The printed potential energy (8) and Rayleigh function (9) instead write
  (z_v - z_s + l theta) with a theta that is positive nose *down* (their front
  term is z_s - z_usf - a theta): read in our convention they put the seat at
  +l, ahead of the centre of mass.  The two describe different machines; set
  ``x_v = +0.25`` for the energy's reading.

The front suspension is a telescopic fork inclined at the castor angle; eq. (1)
gives its vertical equivalents k_sf = k_1/cos^2(eps), c_sf = c_1/cos^2(eps).
The rear reduction of eq. (5) is not applied here: ``k_sr`` and ``c_sr`` are
the vertical equivalents, as Table 1 lists them; ``motoride.rear_equivalent``
applies eq. (5) to the spring-damper's own values when they are known.
"""

import sympy as sp

from motoride.derivation import (
    Damper,
    Model,
    Occupant,
    Output,
    Parameter,
    Wheel,
    d,
    dynamicsymbols,
)

z_usf, z_usr, z_v, z_s, theta, z_h = dynamicsymbols("z_usf z_usr z_v z_s theta z_h")
xi_f, xi_r = dynamicsymbols("xi_f xi_r")

(m_usf, m_usr, m_s, m_v, I_yg, k_1, c_1, castor_deg, k_sr, c_sr, a, b) = sp.symbols(
    "m_usf m_usr m_s m_v I_yg k_1 c_1 castor_deg k_sr c_sr a b", positive=True
)
k_tf, k_tr, c_tf, c_tr, k_v, c_v, m_h, k_h, c_h = sp.symbols(
    "k_tf k_tr c_tf c_tr k_v c_v m_h k_h c_h", positive=True
)
x_v = sp.Symbol("x_v", real=True)
eps = sp.Symbol("varepsilon", positive=True)
k_sf, c_sf = sp.symbols("k_sf c_sf", positive=True)
c_1_bump, c_1_rebound, c_sr_bump, c_sr_rebound, c_v_bump, c_v_rebound = sp.symbols(
    "c_1_bump c_1_rebound c_sr_bump c_sr_rebound c_v_bump c_v_rebound", positive=True
)


# Vertical displacement of the body at the front and rear suspension mounts and
# at the seat mount (small pitch angles).
front_mount = z_s + a * theta
rear_mount = z_s - b * theta
seat_mount = z_s + x_v * theta

T = (
    m_usf * d(z_usf) ** 2
    + m_usr * d(z_usr) ** 2
    + m_v * d(z_v) ** 2
    + m_s * d(z_s) ** 2
    + I_yg * d(theta) ** 2
    + m_h * d(z_h) ** 2
) / 2

V = (
    k_tf * (z_usf - xi_f) ** 2
    + k_tr * (z_usr - xi_r) ** 2
    + k_sf * (front_mount - z_usf) ** 2
    + k_sr * (rear_mount - z_usr) ** 2
    + k_v * (z_v - seat_mount) ** 2
    + k_h * (z_h - z_v) ** 2
) / 2

R = (
    c_tf * (d(z_usf) - d(xi_f)) ** 2
    + c_tr * (d(z_usr) - d(xi_r)) ** 2
    + c_sf * (d(front_mount) - d(z_usf)) ** 2
    + c_sr * (d(rear_mount) - d(z_usr)) ** 2
    + c_v * (d(z_v) - d(seat_mount)) ** 2
    + c_h * (d(z_h) - d(z_v)) ** 2
) / 2

MODEL = Model(
    name="motorcycle",
    title="6-DOF in-plane motorcycle: wheels, sprung body bounce and pitch, seat, rider",
    source="castor-angle paper, eqs. (1), (7)-(9), Table 1",
    conventions=__doc__,
    coordinates=(z_usf, z_usr, z_v, z_s, theta, z_h),
    coordinate_meanings=(
        "front unsprung mass (wheel centre) vertical displacement, m",
        "rear unsprung mass (wheel centre) vertical displacement, m",
        "seat vertical displacement, m",
        "sprung body centre of mass vertical displacement (bounce), m",
        "sprung body pitch angle, positive nose up, rad",
        "rider vertical displacement, m",
    ),
    inputs=(xi_f, xi_r),
    input_meanings=(
        "road height under the front tyre, m",
        "road height under the rear tyre, m",
    ),
    input_positions=(a, -b),
    parameters=(
        Parameter(m_usf, "mass", 18.0, "front unsprung mass (Table 1)"),
        Parameter(m_usr, "mass", 20.0, "rear unsprung mass (Table 1)"),
        Parameter(m_s, "mass", 192.0, "sprung mass (Table 1)"),
        Parameter(m_v, "mass", 5.0, "mass of the seat (Table 1)"),
        Parameter(I_yg, "inertia", 63.125, "sprung body pitch moment of inertia (Table 1)"),
        Parameter(k_1, "stiffness", 18000.0, "front fork stiffness along the fork (Table 1)"),
        Parameter(c_1, "damping", 800.0, "front fork damping along the fork (Table 1)"),
        Parameter(
            castor_deg,
            "angle_deg",
            27.0,
            "castor angle of the fork (the paper's case; its study spans 27-35)",
            latex=r"\varepsilon_{\deg}",
        ),
        Parameter(k_sr, "stiffness", 30000.0, "rear suspension vertical stiffness (Table 1)"),
        Parameter(c_sr, "damping", 1490.0, "rear suspension vertical damping (Table 1)"),
        Parameter(a, "length", 0.755, "centre of mass to front axle (Table 1)"),
        Parameter(b, "length", 0.755, "centre of mass to rear axle (Table 1)"),
        Parameter(k_tf, "stiffness", 130000.0, "front tyre stiffness (Table 1)"),
        Parameter(k_tr, "stiffness", 141000.0, "rear tyre stiffness (Table 1)"),
        Parameter(c_tf, "damping", 0.0, "front tyre damping (0: the paper's assumption)"),
        Parameter(c_tr, "damping", 0.0, "rear tyre damping (0: the paper's assumption)"),
        Parameter(k_v, "stiffness", 15000.0, "seat stiffness (Table 1)"),
        Parameter(c_v, "damping", 200.0, "seat damping (Table 1)"),
        Parameter(m_h, "mass", 70.0, "rider mass (Table 1)"),
        Parameter(k_h, "stiffness", 390000.0, "rider stiffness (Table 1)"),
        Parameter(c_h, "damping", 4224.0, "rider damping (Table 1)"),
        Parameter(
            x_v,
            "position",
            -0.25,
            "seat position ahead of the centre of mass (Table 1's l = 0.25 m, "
            "behind the centre of mass as the printed matrices (16) place it)",
        ),
        Parameter(c_1_bump, "damping", 800.0, "front fork damping in compression (Table 1's c_1)"),
        Parameter(
            c_1_rebound, "damping", 800.0, "front fork damping in extension (Table 1's c_1)"
        ),
        Parameter(c_sr_bump, "damping", 1490.0, "rear damping in compression (Table 1's c_sr)"),
        Parameter(c_sr_rebound, "damping", 1490.0, "rear damping in extension (Table 1's c_sr)"),
        Parameter(c_v_bump, "damping", 200.0, "seat damping in compression (Table 1's c_v)"),
        Parameter(c_v_rebound, "damping", 200.0, "seat damping in extension (Table 1's c_v)"),
    ),
    definitions=(
        (eps, castor_deg * sp.pi / 180),
        (k_sf, k_1 / sp.cos(eps) ** 2),
        (c_sf, c_1 / sp.cos(eps) ** 2),
    ),
    T=T,
    V=V,
    R=R,
    rotations=(theta,),
    wheels=(
        Wheel("front", z_usf, xi_f, k_tf, c_tf, suspension="front", meaning="front wheel"),
        Wheel("rear", z_usr, xi_r, k_tr, c_tr, suspension="rear", meaning="rear wheel"),
    ),
    dampers=(
        Damper("front", c_1, c_1_bump, c_1_rebound, meaning="fork damper, along the fork"),
        Damper("rear", c_sr, c_sr_bump, c_sr_rebound, meaning="rear damper, vertical"),
        Damper("seat", c_v, c_v_bump, c_v_rebound, meaning="seat cushion's damping"),
    ),
    outputs=(
        Output(
            "deflection",
            "front",
            front_mount - z_usf,
            "m",
            "front suspension deflection, vertical (along the fork: it over cos(castor)), m, "
            "positive in extension",
        ),
        Output(
            "deflection",
            "rear",
            rear_mount - z_usr,
            "m",
            "rear suspension deflection, vertical, m, positive in extension",
        ),
        Output(
            "deflection",
            "seat",
            z_v - seat_mount,
            "m",
            "seat cushion deflection, m, positive in extension",
        ),
        Output(
            "deflection",
            "rider",
            z_h - z_v,
            "m",
            "rider's body on the seat (z_h - z_v), m, positive in extension",
        ),
    ),
    occupants=(
        Occupant("seat", z=z_v, r_y=theta, meaning="the seat surface, pitching with the body"),
        Occupant("rider", z=z_h, r_y=theta, meaning="the rider"),
    ),
    comfort_point="rider",
    mode_names={
        z_s: "bounce",
        theta: "pitch",
        z_usf: "front wheel hop",
        z_usr: "rear wheel hop",
        z_v: "seat",
        z_h: "rider",
    },
    gravity=m_usf * z_usf + m_usr * z_usr + m_v * z_v + m_s * z_s + m_h * z_h,
)
