"""Roads: what a vehicle drives on.

Deterministic roads (:mod:`motoride.roads.basic`): :class:`Sine` (the paper's
eq. 18), :class:`Bump` (a cosine bump) and :class:`Profile` (any sampled road,
linear between samples).  Random roads (:mod:`motoride.roads.iso8608`): the
ISO 8608 spectra :class:`RoadSpectrum` of the road classes A-H and seeded
profiles drawn from them (:func:`random_profile`).

Every road has ``excitation(wheel_delays)``: what :mod:`motoride.solve`
integrates (:mod:`motoride.solve.excitation`).
"""

from motoride.errors import RoadError
from motoride.roads.basic import (
    DEFAULT_SPEED,
    REAR_INPUTS,
    Bump,
    Profile,
    Road,
    Sine,
    begins_in_equilibrium,
)
from motoride.roads.iso8608 import (
    DEFAULT_BAND,
    N0,
    ROAD_CLASSES,
    WAVINESS,
    RandomRoad,
    RoadSpectrum,
    iso8608,
    random_profile,
)
from motoride.roads.options import make_road
from motoride.solve.excitation import (
    AnalyticExcitation,
    Excitation,
    InputGroup,
    PiecewiseLinearExcitation,
    SwitchedTerm,
)

__all__ = [
    "DEFAULT_BAND",
    "DEFAULT_SPEED",
    "N0",
    "REAR_INPUTS",
    "ROAD_CLASSES",
    "WAVINESS",
    "AnalyticExcitation",
    "Bump",
    "Excitation",
    "InputGroup",
    "PiecewiseLinearExcitation",
    "Profile",
    "RandomRoad",
    "Road",
    "RoadError",
    "RoadSpectrum",
    "Sine",
    "SwitchedTerm",
    "begins_in_equilibrium",
    "iso8608",
    "make_road",
    "random_profile",
]
