"""Controllers: the interface, behaviours, the subsumption arbiter, the paper's controllers,
the baselines and the registry of controllers by name (``registry``)."""

from patchsort.control.base import Command, Controller, Counters
from patchsort.control.registry import (
    controller_factory,
    controller_names,
    make_controller,
    register_behaviours,
    register_controller,
)

__all__ = ["Command", "Controller", "Counters", "controller_factory", "controller_names",
           "make_controller", "register_behaviours", "register_controller"]
