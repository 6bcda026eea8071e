"""Tables 2 and 3 of the castor-angle paper, as printed.

Table 2, "Maximum accelerations at different castor angles": columns z_s, z_v,
z_h in m/s^2 and theta in what the header calls deg/s^2 (the values are rad/s^2:
see the reproduction report).  Table 3, "Weighted root mean square (r.m.s.) of
acceleration": the rider's z_h in m/s^2.

The extracted text of Table 2's header is garbled ("\\ddot{z}_{a}", "\\ddot{z}"),
and its first row is printed twice, once broken ("2,025  6.010  ...  2 (01");
the clean row is the one kept here.
"""

CASTOR_DEG = (27, 28, 29, 30, 31, 32, 33, 34, 35)

TABLE2_COLUMNS = ("z_s", "z_v", "z_h", "theta")
TABLE2_UNITS_PRINTED = {"z_s": "m/s^2", "z_v": "m/s^2", "z_h": "m/s^2", "theta": "deg/s^2"}

TABLE2 = {
    27: (3.835, 6.910, 6.992, 2.601),
    28: (3.821, 6.909, 6.989, 2.580),
    29: (3.807, 6.908, 6.986, 2.558),
    30: (3.791, 6.902, 6.983, 2.535),
    31: (3.775, 6.904, 6.979, 2.511),
    32: (3.759, 6.893, 6.975, 2.487),
    33: (3.742, 6.890, 6.970, 2.463),
    34: (3.725, 6.878, 6.966, 2.438),
    35: (3.707, 6.873, 6.961, 2.412),
}
"""Castor angle (deg) -> (z_s, z_v, z_h, theta) peak accelerations as printed."""

TABLE3 = {
    27: 4.036,
    28: 4.023,
    29: 4.009,
    30: 3.996,
    31: 3.982,
    32: 3.968,
    33: 3.953,
    34: 3.938,
    35: 3.924,
}
"""Castor angle (deg) -> the rider's "weighted" r.m.s. acceleration, m/s^2, as printed."""

TEXT_VALUES = {
    "front unsprung steady amplitude": 2.2,
    "front unsprung max displacement": 0.030,
    "rear unsprung max displacement": 0.029,
    "rear minus front unsprung max acceleration": 8.0,
    "sprung max vertical acceleration": 3.84,
    "sprung max angular acceleration": 2.601,
    "seat max acceleration": 6.910,
    "rider max acceleration": 6.992,
    "time of seat and rider max": 1.65,
}
"""Figures quoted in the text of section 5 for the 27 degree case (SI units)."""

TEXT_UNITS = {
    "front unsprung steady amplitude": "m/s^2",
    "front unsprung max displacement": "m",
    "rear unsprung max displacement": "m",
    "rear minus front unsprung max acceleration": "m/s^2",
    "sprung max vertical acceleration": "m/s^2",
    "sprung max angular acceleration": "rad/s^2",
    "seat max acceleration": "m/s^2",
    "rider max acceleration": "m/s^2",
    "time of seat and rider max": "s",
}
"""The unit of each of :data:`TEXT_VALUES` (the text gives none)."""
