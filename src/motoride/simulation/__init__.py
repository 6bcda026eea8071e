"""A model driven along a road: the drive path, its responses, metrics, contact and criteria.

==============================================  ==========================================
:mod:`motoride.simulation.drive`                :func:`simulate` and the drive path
                                                :func:`drive` every door goes through
:mod:`motoride.simulation.grid`                 the time grid and the steps that resolve
:mod:`motoride.simulation.response`             :class:`Response`: histories, exact peaks
:mod:`motoride.simulation.metrics`              metric names and :class:`Metrics`
:mod:`motoride.simulation.streaming`            metrics of batches without histories
:mod:`motoride.simulation.elements`             unilateral tyres and :class:`Stop`
:mod:`motoride.simulation.contact`              runs with them, event to event
:mod:`motoride.simulation.contact_response`     their flights and stop engagements
:mod:`motoride.simulation.criteria`             suspension travel, tyre loads, contact
==============================================  ==========================================
"""

from motoride.simulation.contact_response import (
    ContactReport,
    ContactResponse,
    Flight,
    StopEngagement,
)
from motoride.simulation.criteria import (
    WheelCriteria,
    dynamic_tyre_load,
    static_tyre_loads,
    suspension_criteria,
    suspension_deflection,
)
from motoride.simulation.drive import (
    METHODS,
    Drive,
    drive,
    simulate,
    simulate_random_road,
    start_of,
)
from motoride.simulation.elements import CONTACTS, MIN_FLIGHT, Stop, parse_stop
from motoride.simulation.grid import (
    DT,
    SAMPLES_PER_PERIOD,
    T_END,
    aligned_step,
    largest_step,
    time_grid,
)
from motoride.simulation.metrics import KINDS, Metrics
from motoride.simulation.response import PEAK_KINDS, Peak, Response

__all__ = [
    "CONTACTS",
    "DT",
    "KINDS",
    "METHODS",
    "MIN_FLIGHT",
    "PEAK_KINDS",
    "SAMPLES_PER_PERIOD",
    "T_END",
    "ContactReport",
    "ContactResponse",
    "Drive",
    "Flight",
    "Metrics",
    "Peak",
    "Response",
    "Stop",
    "StopEngagement",
    "WheelCriteria",
    "aligned_step",
    "drive",
    "dynamic_tyre_load",
    "largest_step",
    "parse_stop",
    "simulate",
    "simulate_random_road",
    "start_of",
    "static_tyre_loads",
    "suspension_criteria",
    "suspension_deflection",
    "time_grid",
]
