"""patchsort: swarm robots sorting coloured pucks with on-board fisheye cameras.

Reproduces "Accelerated Patch Sorting by a Robotic Swarm" (PROXIMAL vs SEEKER) on a real
physics engine, with calibrated fisheye cameras, and runs seeded experiments at scale.
"""

from patchsort._version import __version__
from patchsort.config import Config, ConfigError
from patchsort.simulation import Simulation
from patchsort.world.state import WorldState

__all__ = ["Config", "ConfigError", "Simulation", "WorldState", "__version__"]
