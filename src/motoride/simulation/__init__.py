"""A model driven along a road: the drive path, its responses, metrics and contact."""

from motoride.simulation.drive import *  # noqa: F403
