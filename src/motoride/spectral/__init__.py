"""The frequency domain in one place: modes, frequency responses, ISO 8608 roads.

A face over the modules that hold them, for interactive use::

    from motoride import spectral
    spectral.damped_modes(bike)            # motoride.spectral.modes
    spectral.frequency_response(bike, f)   # motoride.spectral.frequency
    spectral.iso8608("C")                  # motoride.roads.iso8608
"""

from motoride.errors import SpectralError
from motoride.roads.iso8608 import (
    DEFAULT_BAND,
    N0,
    ROAD_CLASSES,
    WAVINESS,
    RoadSpectrum,
    iso8608,
    random_profile,
)
from motoride.simulation import aligned_step, simulate_random_road
from motoride.spectral.frequency import (
    FrequencyResponse,
    SpectralResponse,
    SpeedStudy,
    frequency_response,
    response_psd,
    spectral_response,
    speed_study,
)
from motoride.spectral.modes import (
    DampedModes,
    UndampedModes,
    damped_modes,
    mode_summary,
    undamped_modes,
)

__all__ = [
    "DEFAULT_BAND",
    "N0",
    "ROAD_CLASSES",
    "WAVINESS",
    "DampedModes",
    "FrequencyResponse",
    "RoadSpectrum",
    "SpectralError",
    "SpectralResponse",
    "SpeedStudy",
    "UndampedModes",
    "aligned_step",
    "damped_modes",
    "frequency_response",
    "iso8608",
    "mode_summary",
    "random_profile",
    "response_psd",
    "simulate_random_road",
    "spectral_response",
    "speed_study",
    "undamped_modes",
]
