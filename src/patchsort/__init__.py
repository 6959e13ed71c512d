"""patchsort: swarm robots sorting coloured pucks with on-board fisheye cameras.

Reproduces "Accelerated Patch Sorting by a Robotic Swarm" (PROXIMAL vs SEEKER) on a real
physics engine, with calibrated fisheye cameras, and runs seeded experiments at scale.
"""

from patchsort.config import Config, ConfigError
from patchsort.simulation import Simulation
from patchsort.world.state import WorldState

__all__ = ["Config", "ConfigError", "Simulation", "WorldState"]
__version__ = "0.1.0"
