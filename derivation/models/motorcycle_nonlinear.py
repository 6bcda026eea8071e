"""The paper's motorcycle at finite motion: exact pitch, a raked sliding fork, preloads, gravity.

The machine of ``motorcycle.py`` (castor-angle paper, Table 1, the same parameters
with the same names and defaults) with what its linear equations leave out:

* the sprung body pitches through sin and cos: a point of the body at signed
  distance x ahead of the centre of mass, at the centre of mass' height,
  rises ``z_s + x*sin(theta)`` and moves ``x*(cos(theta) - 1)`` forward;
* the front wheel centre slides along the steering axis, fixed in the pitching
  body at the castor angle ``eps`` (top rearwards) through the body point
  x = a.  With the wheel centre at height ``z_usf`` the fork's extension along
  the axis is ``s_f = (z_s + a*sin(theta) - z_usf) / cos(eps + theta)``: eq. (1)'s
  ``k_sf = k_1/cos^2(eps)`` is its first-order form;
* the seat spring acts vertically between the seat and the body point x = x_v,
  the rider's on the seat; seat and rider ride on the pitching body, their
  kinetic energy includes the horizontal motion ``x_v*(cos(theta) - 1)``;
* gravity ``m g z`` on every mass and the springs' preloads, in V;
* a rising-rate rear linkage: the rear wheel rate grows with compression
  ``delta`` (from static, vertical) as ``k_sr*(1 + progression_sr*delta/travel_sr)``,
  so the spring force is ``W_r + k_sr*delta + k_sr*progression_sr*delta**2/(2*travel_sr)``.
  ``k_sr`` is the rate at the static sag, the paper's linearised coefficient
  (eq. (4): "the first-order coefficient of the polynomial" of force in travel).

Sign conventions
----------------
Those of ``motorcycle.py``: vertical displacements positive up, ``theta`` positive
nose up, the seat at ``x_v`` (default -0.25 m, behind the centre of mass).  Every
coordinate is measured from the static equilibrium: the preloads are the
static loads, given by the definitions below, so that the reference
configuration (all coordinates zero, zero pitch) is the equilibrium for every
parameter set.  Deflections are positive in extension and zero at static: the
model's ``static:deflection:*`` read 0, the sags themselves being ``W_f/k_sf`` (front,
vertical) and ``W_r/k_sr`` (rear).  The tyre loads are the whole loads, as for every
non-linear model (a tyre leaves the road when its load reaches zero): the static loads
``W_f + m_usf*g`` and ``W_r + m_usr*g`` (each wheel's ``static_load``) plus the changes
beyond them, which are ``motorcycle``'s tyre loads.

When the linearisation is the paper's
-------------------------------------
At the equilibrium the mass matrix, the damping matrix and the input matrices
of this model equal those of ``motorcycle`` exactly, for every parameter set:

* the reference is the equilibrium with zero pitch (the preloads above), so no
  static offset enters a sin, a cos or a mount's position;
* every point where a force or a mass acts on the body (the rear mount, the
  seat mount, the fork axis' point) is at the centre of mass' height: its
  height ``x*sin(theta)`` has no curvature at zero pitch, so neither gravity nor
  a preload times that curvature adds stiffness;
* masses carried on the body move horizontally by ``x*(cos(theta) - 1)``, of
  second order: their horizontal kinetic energy is of fourth order;
* ``m_usf`` is the paper's vertical equivalent of the front unsprung mass
  ("equivalent masses relative to the centre of the wheels"): the wheel's
  horizontal motion along the raked fork (``s_f' * sin(eps)``) is part of that
  reduction and has no kinetic energy of its own here (it would add
  ``m_usf*tan(eps)**2`` in the fork's direction: 4.7 kg at 27 degrees);
* damping forces vanish at rest, so R's curvature only gives C;
* the rear progression changes the rate only away from static.

The stiffness matrix differs by one physical term: the fork carries its static
force ``F_1 = W_f*cos(eps)`` (``W_f`` the front's static load) along an axis that
pitches with the body, and pitching changes the fork's rake.  This adds the
geometric stiffness ``-F_1 * d2(s_f)/dq2`` at the equilibrium::

    dK[z_s, theta]   = dK[theta, z_s]   = -W_f*tan(eps)
    dK[z_usf, theta] = dK[theta, z_usf] = +W_f*tan(eps)
    dK[theta, theta]                    = -2*a*W_f*tan(eps)

(at Table 1 and 27 degrees: W_f = 1188 N, 605 N/rad beside -9282 in K[z_s, theta],
6.5 %, and 914 N m/rad beside 30962 in K[theta, theta], 3.0 %).  It vanishes at zero castor and
without gravity (g -> 0), where the linearisation is the paper's to rounding; no
placement of the fork's points removes it at a non-zero castor (the cross terms
come from d(1/cos(eps + theta))/d(theta) alone).

Damping
-------
R is quadratic in the rates with the exact kinematics' coefficients ``c_1`` (along
the fork), ``c_sr`` and ``c_v``: what the linearisation sees.  The three dampers are
also declared as bump/rebound dampers (``c_1_bump``, ``c_1_rebound``, ...: the names
and defaults of ``motorcycle``), so the time-domain engine switches each one's
coefficient with the sign of its deflection's rate, at events, on the exact
kinematics (``c_1_*`` along the fork, as ``c_1``); R then carries the linear part
and the pieces the difference.  Unless given, bump and rebound equal the linear
coefficient, and the model is the smooth one.
"""

from dataclasses import replace

import sympy as sp

from motoride.derivation import Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols
from motoride.derivation.models import motorcycle
from motoride.derivation.models.motorcycle import (
    I_yg,
    a,
    b,
    c_1,
    c_1_bump,
    c_1_rebound,
    c_h,
    c_sr,
    c_sr_bump,
    c_sr_rebound,
    c_tf,
    c_tr,
    c_v,
    c_v_bump,
    c_v_rebound,
    castor_deg,
    k_1,
    k_h,
    k_sr,
    k_tf,
    k_tr,
    k_v,
    m_h,
    m_s,
    m_usf,
    m_usr,
    m_v,
    x_v,
)

z_usf, z_usr, z_v, z_s, theta, z_h = dynamicsymbols("z_usf z_usr z_v z_s theta z_h")
xi_f, xi_r = dynamicsymbols("xi_f xi_r")

# Table 1 and the seat's place are declared once, in motorcycle.py (symbol, unit, default,
# meaning), so that the two models cannot disagree; here two meanings say what the same
# number is in this model.
_LINEAR = {parameter.symbol: parameter for parameter in motorcycle.MODEL.parameters}
_AS_HERE = {
    m_usf: "front unsprung mass, vertical equivalent (Table 1)",
    k_sr: "rear wheel rate at the static sag (Table 1)",
}
TABLE_1 = tuple(
    replace(_LINEAR[s], meaning=_AS_HERE.get(s, _LINEAR[s].meaning))
    for s in (m_usf, m_usr, m_s, m_v, I_yg, k_1, c_1, castor_deg, k_sr, c_sr, a, b)
    + (k_tf, k_tr, c_tf, c_tr, k_v, c_v, m_h, k_h, c_h, x_v)
)
"""The motorcycle's parameters this model shares with ``motorcycle``, in its order."""
DAMPER_PIECES = tuple(
    _LINEAR[s] for s in (c_1_bump, c_1_rebound, c_sr_bump, c_sr_rebound, c_v_bump, c_v_rebound)
)
"""The dampers' bump and rebound coefficients, as ``motorcycle`` declares them."""

g, travel_sr = sp.symbols("g travel_sr", positive=True)
progression_sr = sp.Symbol("progression_sr", nonnegative=True)
eps = sp.Symbol("varepsilon", positive=True)
W_v, W_h, W_f, W_r, F_1 = sp.symbols("W_v W_h W_f W_r F_1", real=True)

# Extensions from static (positive in extension) with the exact kinematics.
fork = (z_s + a * sp.sin(theta) - z_usf) / sp.cos(eps + theta)  # along the steering axis
rear = z_s - b * sp.sin(theta) - z_usr  # vertical, at x = -b
seat = z_v - z_s - x_v * sp.sin(theta)  # vertical, at x = x_v
rider = z_h - z_v
carried_x = x_v * (sp.cos(theta) - 1)  # horizontal displacement of seat and rider

T = (
    m_usf * d(z_usf) ** 2
    + m_usr * d(z_usr) ** 2
    + m_s * d(z_s) ** 2
    + I_yg * d(theta) ** 2
    + m_v * (d(z_v) ** 2 + d(carried_x) ** 2)
    + m_h * (d(z_h) ** 2 + d(carried_x) ** 2)
) / 2

rear_compression = -rear
V = (
    g * (m_usf * z_usf + m_usr * z_usr + m_s * z_s + m_v * z_v + m_h * z_h)
    # tyres, compressed at static by the wheel's load and its own weight
    + k_tf * (z_usf - xi_f) ** 2 / 2
    - (W_f + m_usf * g) * (z_usf - xi_f)
    + k_tr * (z_usr - xi_r) ** 2 / 2
    - (W_r + m_usr * g) * (z_usr - xi_r)
    # the fork along its axis, carrying F_1 at static
    + k_1 * fork**2 / 2
    - F_1 * fork
    # the rising-rate rear: force W_r + k_sr*delta*(1 + progression*delta/(2*travel))
    + W_r * rear_compression
    + k_sr * rear_compression**2 / 2
    + k_sr * progression_sr * rear_compression**3 / (6 * travel_sr)
    # seat and rider
    + k_v * seat**2 / 2
    - W_v * seat
    + k_h * rider**2 / 2
    - W_h * rider
)

R = (
    c_tf * (d(z_usf) - d(xi_f)) ** 2
    + c_tr * (d(z_usr) - d(xi_r)) ** 2
    + c_1 * d(fork) ** 2
    + c_sr * d(rear) ** 2
    + c_v * d(seat) ** 2
    + c_h * d(rider) ** 2
) / 2

MODEL = Model(
    name="motorcycle_nonlinear",
    title="6-DOF in-plane motorcycle at finite motion: exact pitch, raked fork, preloads, gravity",
    source="castor-angle paper, eqs. (1), (4), (7)-(9), Table 1; exact kinematics",
    conventions=__doc__,
    nonlinear=True,
    coordinates=(z_usf, z_usr, z_v, z_s, theta, z_h),
    coordinate_meanings=(
        "front unsprung mass (wheel centre) vertical displacement from static, m",
        "rear unsprung mass (wheel centre) vertical displacement from static, m",
        "seat vertical displacement from static, m",
        "sprung body centre of mass vertical displacement from static (bounce), m",
        "sprung body pitch angle, positive nose up, rad",
        "rider vertical displacement from static, m",
    ),
    inputs=(xi_f, xi_r),
    input_meanings=(
        "road height under the front tyre, m",
        "road height under the rear tyre, m",
    ),
    input_positions=(a, -b),
    parameters=(
        *TABLE_1,
        Parameter(g, "acceleration", 9.81, "acceleration of gravity"),
        Parameter(
            progression_sr,
            "ratio",
            0.0,
            "rise of the rear wheel rate over travel_sr of bump, as a fraction of k_sr "
            "(0: the paper's linear rear)",
        ),
        Parameter(
            travel_sr,
            "length",
            0.1,
            "rear bump travel from static over which the rate rises by progression_sr",
        ),
        *DAMPER_PIECES,
    ),
    definitions=(
        (eps, castor_deg * sp.pi / 180),
        (W_h, m_h * g),
        (W_v, (m_v + m_h) * g),
        (W_f, (m_s * g * b + W_v * (b + x_v)) / (a + b)),
        (W_r, (m_s * g * a + W_v * (a - x_v)) / (a + b)),
        (F_1, W_f * sp.cos(eps)),
    ),
    T=T,
    V=V,
    R=R,
    rotations=(theta,),
    wheels=(
        Wheel(
            "front",
            z_usf,
            xi_f,
            k_tf,
            c_tf,
            suspension="front",
            meaning="front wheel",
            static_load=W_f + m_usf * g,
        ),
        Wheel(
            "rear",
            z_usr,
            xi_r,
            k_tr,
            c_tr,
            suspension="rear",
            meaning="rear wheel",
            static_load=W_r + m_usr * g,
        ),
    ),
    dampers=motorcycle.MODEL.dampers,
    outputs=(
        Output(
            "deflection",
            "front",
            fork * sp.cos(eps),
            "m",
            "front suspension deflection from static, vertical equivalent (the fork's "
            "extension times cos(castor)), m, positive in extension",
        ),
        Output(
            "deflection",
            "rear",
            rear,
            "m",
            "rear suspension deflection from static, vertical, m, positive in extension",
        ),
        Output(
            "deflection",
            "seat",
            seat,
            "m",
            "seat cushion deflection from static, m, positive in extension",
        ),
        Output(
            "deflection",
            "rider",
            rider,
            "m",
            "rider's body on the seat (z_h - z_v) from static, m, positive in extension",
        ),
        Output(
            "travel",
            "fork",
            fork,
            "m",
            "fork extension from static along the steering axis, m, positive in extension",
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
)
