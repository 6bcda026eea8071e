"""ISO 2631-1:1997 whole-body vibration: weightings, metrics, the comfort scale, ride comfort.

======================================  ============================================
:mod:`motoride.comfort.weighting`       the six frequency weightings of Annex A
:mod:`motoride.comfort.filtering`       their exact application to sampled signals,
                                        and the weighted r.m.s.
:mod:`motoride.comfort.measures`         r.m.s., running r.m.s., MTVV, VDV, crest
                                        factor (clause 6)
:mod:`motoride.comfort.scale`           the comfort reactions of Annex C, the axis
                                        multiplying factors and the vector sum
:mod:`motoride.comfort.ride`            evaluation of a signal, of a response's
                                        coordinate, and of a vehicle's occupants
======================================  ============================================

Everything is importable from ``motoride.comfort`` itself.
"""

from motoride.comfort.filtering import apply_weighting, weighted_rms
from motoride.comfort.measures import (
    BASIC_METHOD_CREST_FACTOR,
    INTEGRATION_TIME,
    MTVV_RATIO_LIMIT,
    RUNNING_METHODS,
    VDV_RATIO_LIMIT,
    crest_factor,
    mtvv,
    rms,
    running_rms,
    vdv,
)
from motoride.comfort.ride import (
    ComfortEvaluation,
    OccupantComfort,
    RideComfort,
    evaluate,
    evaluate_response,
    ride_comfort,
)
from motoride.comfort.scale import (
    AXIS_WEIGHTINGS,
    COMFORT_SCALE,
    MULTIPLYING_FACTORS,
    ComfortBand,
    comfort_categories,
    comfort_label,
    multiplying_factor,
    multiplying_factors,
    vibration_total_value,
)
from motoride.comfort.weighting import (
    METHODS,
    WEIGHTING_NAMES,
    WEIGHTINGS,
    WeightingParameters,
    frequency_weighting,
    weighting_parameters,
    weighting_tf,
)
from motoride.errors import ComfortError

__all__ = [
    "AXIS_WEIGHTINGS",
    "BASIC_METHOD_CREST_FACTOR",
    "COMFORT_SCALE",
    "INTEGRATION_TIME",
    "METHODS",
    "MTVV_RATIO_LIMIT",
    "MULTIPLYING_FACTORS",
    "RUNNING_METHODS",
    "VDV_RATIO_LIMIT",
    "WEIGHTINGS",
    "WEIGHTING_NAMES",
    "ComfortBand",
    "ComfortError",
    "ComfortEvaluation",
    "OccupantComfort",
    "RideComfort",
    "WeightingParameters",
    "apply_weighting",
    "comfort_categories",
    "comfort_label",
    "crest_factor",
    "evaluate",
    "evaluate_response",
    "frequency_weighting",
    "multiplying_factor",
    "multiplying_factors",
    "mtvv",
    "ride_comfort",
    "rms",
    "running_rms",
    "vdv",
    "vibration_total_value",
    "weighted_rms",
    "weighting_parameters",
    "weighting_tf",
]
