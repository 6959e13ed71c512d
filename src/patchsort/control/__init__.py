"""Controllers: behaviours, the subsumption arbiter and the registry of controllers."""

from patchsort.control.base import (
    Command,
    Controller,
    controller_factory,
    controller_names,
    make_controller,
    register_controller,
)

__all__ = ["Command", "Controller", "controller_factory", "controller_names", "make_controller",
           "register_controller"]
