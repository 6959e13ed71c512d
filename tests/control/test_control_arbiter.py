"""The simplified subsumption arbiter: priority, keeping control mid-cycle, no extra draws."""

from __future__ import annotations

from control_helpers import percept

from patchsort.control.arbiter import Behaviour, Subsumption
from patchsort.percept import Percept


class Probe(Behaviour):
    """A behaviour that records how often it was asked and can hold control for a while."""

    def __init__(self, name: str, ready: bool, hold: int = 0, command=(0.5, 0.5)) -> None:
        self.name = name
        self._ready = ready
        self.hold = hold
        self.asked = 0
        self.acted = 0
        self._left = 0
        self.command = command

    @property
    def busy(self) -> bool:
        return self._left > 0

    def ready(self, percept: Percept) -> bool:
        self.asked += 1
        if self._ready:
            self._left = self.hold
        return self._ready

    def act(self, percept: Percept):
        self.acted += 1
        self._left = max(0, self._left - 1)
        return self.command


def test_first_ready_behaviour_wins_and_lower_ones_are_not_asked() -> None:
    high, mid, low = Probe("high", False), Probe("mid", True), Probe("low", True)
    ctl = Subsumption([high, mid, low], Probe("default", True))
    assert ctl.behaviour == "none"
    assert ctl.act(percept()) == (0.5, 0.5)
    assert ctl.behaviour == "mid"
    assert (high.asked, mid.asked, low.asked) == (1, 1, 0)


def test_none_ready_falls_back_to_default() -> None:
    default = Probe("straight", True, command=(1.0, 0.0))
    ctl = Subsumption([Probe("a", False), Probe("b", False)], default)
    assert ctl.act(percept()) == (1.0, 0.0)
    assert ctl.behaviour == "straight"


def test_behaviour_mid_cycle_keeps_control_and_nobody_is_asked() -> None:
    high = Probe("high", False)
    cycle = Probe("cycle", True, hold=4)
    ctl = Subsumption([high, cycle], Probe("default", True))
    for _ in range(4):
        ctl.act(percept())
        assert ctl.behaviour == "cycle"
    # the cycle was chosen once and kept for its 4 steps: the higher layer was asked once
    assert high.asked == 1 and cycle.asked == 1 and cycle.acted == 4
    ctl.act(percept())
    assert high.asked == 2 and cycle.asked == 2


def test_commands_are_clipped() -> None:
    ctl = Subsumption([Probe("big", True, command=(3.0, -2.0))], Probe("d", True))
    assert ctl.act(percept()) == (1.0, -1.0)


def test_layer_lookup() -> None:
    a = Probe("a", False)
    ctl = Subsumption([a], Probe("d", True))
    assert ctl.layer("a") is a and ctl.layer("d") is ctl.default
    assert ctl.target is None
