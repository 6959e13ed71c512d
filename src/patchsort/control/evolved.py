"""``evolved``: a small neural controller whose weights are a genome (``patchsort evolve``).

The controller maps a fixed-length feature vector of the percept through one hidden layer
of tanh units (or none: a linear map) to ``(forward, turn)``, each squashed into [-1, 1]
by tanh. It keeps no state and draws no random numbers, so a robot's command is a pure
function of its percept and the genome; one genome drives every robot of a trial.

The features (``feature_names``), for ``n`` puck colours, all in [-1, 1]:

- ``bz_<k>``: the backup-zone proportion of colour k (``Percept.bz``), n values;
- ``wall_left``, ``wall_right``, ``robot_left``, ``robot_right``: the avoidance-zone pixel
  counts squashed as ``c / (c + ZONE_SCALE)``: the zones' pixel totals are facts of the
  camera, which a controller does not import, and the squash keeps a few pixels visible
  while a full zone saturates;
- ``robot_fraction``: p_r as it is;
- ``carrying_<k>``: the carried colour one-hot (all zero when not carrying), n values;
- ``largest_<k>_bearing``, ``largest_<k>_area``: the largest blob of colour k (bearing / pi,
  ground area squashed as ``a / (a + PUCK_AREA)``), 0 and 0 when there is none, 2n values;
- ``smallest_bearing``, ``smallest_area``: the smallest blob of any colour, alike (SEEKER's
  unladen target).

Blobs next to another robot (a puck it carries, ``near_robot``) and blobs without a ground
point (NaN bearing) are left out, as colour-seek leaves them out. That is 4n + 7 features
(19 for the paper's three colours).

The genome is one flat float64 vector: ``W1`` (hidden x features, row-major), ``b1``
(hidden), ``W2`` (2 x hidden), ``b2`` (2); with ``hidden = 0``, ``W`` (2 x features) and
``b`` (2). Its length follows from the number of colours and ``hidden``
(``genome_length``) and is checked whenever a genome is loaded or built.

A genome reaches the controller in one of two ways:

- ``controller.name = "evolved"`` with the section ``[controller.evolved]`` (``hidden``,
  ``weights``): the config holds the whole controller, so a stored trial config repeats the
  trial on its own, on any worker. ``patchsort evolve`` runs its trials so;
- ``controller.name = "evolved:PATH"`` (``--controller evolved:PATH``): the genome file
  ``PATH`` (``patchsort-genome/1``, written by ``patchsort evolve`` as ``best.json``),
  read by the registry (``control.registry``) when the controller is built.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache, partial
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from patchsort.config import Config, ConfigError, ControllerParams
from patchsort.control.base import Command, Controller
from patchsort.percept import Blob, Percept

#: the genome file format this module writes and reads
GENOME_FORMAT = "patchsort-genome/1"
#: avoidance-zone pixel count at which the zone features reach 0.5
ZONE_SCALE = 20.0
#: blob ground area (cm^2) at which the area features reach 0.5: a 6.3 cm puck's top face
PUCK_AREA = math.pi * 3.15**2
#: what the scheme ``evolved:PATH`` starts with
SCHEME = "evolved:"


class EvolvedParams(ControllerParams):
    """The ``evolved`` controller's genome: ``[controller.evolved]`` in a config."""

    hidden: int = Field(4, ge=0, le=64, description="tanh units of the hidden layer "
                        "(0: a linear map from the features to the command)")
    weights: list[float] = Field(default_factory=list, description="the genome: W1, b1, W2, "
                                 "b2 flattened (length 2 + hidden*(features+3) with a hidden "
                                 "layer, 2*(features+1) without)")


def feature_names(n_colours: int) -> list[str]:
    """The names of the features, in the order of ``features``."""
    c = range(n_colours)
    return ([f"bz_{k}" for k in c] + ["wall_left", "wall_right", "robot_left", "robot_right",
                                      "robot_fraction"]
            + [f"carrying_{k}" for k in c]
            + [f"largest_{k}_{what}" for k in c for what in ("bearing", "area")]
            + ["smallest_bearing", "smallest_area"])


def n_features(n_colours: int) -> int:
    """How many features a percept of ``n_colours`` puck colours gives: 4n + 7."""
    return 4 * n_colours + 7


def genome_length(n_colours: int, hidden: int) -> int:
    """The number of weights of a controller with ``hidden`` tanh units."""
    f = n_features(n_colours)
    return 2 * (f + 1) if hidden == 0 else hidden * (f + 1) + 2 * (hidden + 1)


def _squash(x: float, scale: float) -> float:
    return x / (x + scale) if x > 0 else 0.0


def _usable(blob: Blob) -> bool:
    return not blob.near_robot and not math.isnan(blob.bearing)


def features(percept: Percept, n_colours: int) -> np.ndarray:
    """The feature vector of ``percept`` (float64, length ``n_features(n_colours)``)."""
    x = np.zeros(n_features(n_colours))
    x[:n_colours] = percept.bz[:n_colours]
    i = n_colours
    for count in (percept.wall_left, percept.wall_right, percept.robot_left,
                  percept.robot_right):
        x[i] = _squash(float(count), ZONE_SCALE)
        i += 1
    x[i] = percept.robot_fraction
    i += 1
    if percept.carrying is not None and 0 <= percept.carrying < n_colours:
        x[i + percept.carrying] = 1.0
    i += n_colours
    blobs = [b for b in percept.blobs if _usable(b) and 0 <= b.colour < n_colours]
    for b in blobs:  # the largest blob of each colour (the first of equal ones)
        j = i + 2 * b.colour
        area = _squash(b.area, PUCK_AREA)
        if area > x[j + 1]:
            x[j], x[j + 1] = b.bearing / math.pi, area
    i += 2 * n_colours
    if blobs:
        small = min(blobs, key=lambda b: b.area)
        x[i], x[i + 1] = small.bearing / math.pi, _squash(small.area, PUCK_AREA)
    return x


@dataclass(frozen=True)
class Genome:
    """A controller's weights with their layout and where they came from.

    Attributes:
        n_colours: puck colours of the percepts it reads (fixes the features).
        hidden: tanh units of the hidden layer (0: linear).
        weights: the flat genome, float64, length ``genome_length(n_colours, hidden)``.
        provenance: what made it (``patchsort evolve``: generation, fitness, the run's
            settings hash, patchsort version); not read by the controller.
    """

    n_colours: int
    hidden: int
    weights: np.ndarray
    provenance: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        w = np.asarray(self.weights, dtype=np.float64).copy()
        w.setflags(write=False)
        object.__setattr__(self, "weights", w)
        want = genome_length(self.n_colours, self.hidden)
        if w.ndim != 1 or len(w) != want:
            raise ValueError(f"the genome has {w.size} weights; {self.n_colours} colours and "
                             f"{self.hidden} hidden units need {want}")
        if not np.isfinite(w).all():
            raise ValueError("the genome has a weight that is not a finite number")

    def to_dict(self) -> dict[str, Any]:
        """The genome file's content (``GENOME_FORMAT``)."""
        return {"format": GENOME_FORMAT, "n_colours": self.n_colours, "hidden": self.hidden,
                "features": feature_names(self.n_colours),
                "weights": [float(v) for v in self.weights], "provenance": self.provenance}

    @classmethod
    def from_dict(cls, data: Any) -> Genome:
        """A genome from a file's content; ``ValueError`` says what is wrong."""
        if not isinstance(data, dict) or data.get("format") != GENOME_FORMAT:
            raise ValueError(f"not a genome file (no \"format\": \"{GENOME_FORMAT}\")")
        n, hidden, weights = data.get("n_colours"), data.get("hidden"), data.get("weights")
        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise ValueError(f"n_colours is {n!r}, not a whole number >= 1")
        if not isinstance(hidden, int) or isinstance(hidden, bool) or not 0 <= hidden <= 64:
            raise ValueError(f"hidden is {hidden!r}, not a whole number from 0 to 64")
        if not isinstance(weights, list) or not all(
                isinstance(v, int | float) and not isinstance(v, bool) for v in weights):
            raise ValueError("weights is not a list of numbers")
        if data.get("features", feature_names(n)) != feature_names(n):
            raise ValueError("its features are not this patchsort's features for "
                             f"{n} colours")
        provenance = data.get("provenance", {})
        return cls(n, hidden, np.array(weights, dtype=np.float64),
                   provenance if isinstance(provenance, dict) else {})

    def save(self, path: Path) -> None:
        """Write the genome file atomically."""
        from patchsort.outputs import atomic_write, json_text

        atomic_write(path, json_text(self.to_dict()))


def load_genome(path: str | Path, field_name: str = "controller.name") -> Genome:
    """Read a genome file; any problem is a ``ConfigError`` naming ``field_name`` and the
    file, in one line."""
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{field_name}: {SCHEME}{path}: no such genome file") from None
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or type(err).__name__
        raise ConfigError(f"{field_name}: {SCHEME}{path}: cannot be read ({reason})") from None
    except json.JSONDecodeError as err:
        raise ConfigError(f"{field_name}: {SCHEME}{path}: not a genome file (not JSON: "
                          f"{err.msg} at line {err.lineno})") from None
    try:
        return Genome.from_dict(data)
    except ValueError as err:
        raise ConfigError(f"{field_name}: {SCHEME}{path}: {err}") from None


class NeuralController(Controller):
    """The evolved controller: features -> tanh hidden layer -> tanh (forward, turn).

    Args:
        config: the trial's config (its colours fix the features; with ``genome`` None the
            genome is its ``[controller.evolved]`` section).
        rng: the robot's generator (unused: the controller is deterministic).
        genome: the weights, when read from a genome file (``evolved:PATH``).

    Raises:
        ConfigError: the genome does not fit the config's colours.
    """

    Params = EvolvedParams

    def __init__(self, config: Config, rng: np.random.Generator,
                 genome: Genome | None = None) -> None:
        n = len(config.pucks.colours)
        if genome is None:
            params = config.controller.plugin_params(EvolvedParams, "evolved")
            try:
                genome = Genome(n, params.hidden, np.array(params.weights, dtype=np.float64))
            except ValueError as err:
                raise ConfigError(f"controller.evolved.weights: {err}") from None
        elif genome.n_colours != n:
            raise ConfigError(f"controller.name: the genome reads {genome.n_colours} puck "
                              f"colours; this config has {n}")
        self.genome = genome
        self.n_colours = n
        self._w1, self._b1, self._w2, self._b2 = _layers(genome)
        self._behaviour = "evolved"

    @property
    def behaviour(self) -> str:
        return self._behaviour

    def command(self, x: np.ndarray) -> Command:
        """The command for the feature vector ``x``."""
        h = np.tanh(self._w1 @ x + self._b1) if self._w1 is not None else x
        out = np.tanh(self._w2 @ h + self._b2)
        return (float(out[0]), float(out[1]))

    def act(self, percept: Percept | None) -> Command:
        if percept is None:  # never: needs_percept; a blind step drives straight
            return (1.0, 0.0)
        return self.command(features(percept, self.n_colours))


def _layers(genome: Genome) -> tuple[np.ndarray | None, np.ndarray | None,
                                     np.ndarray, np.ndarray]:
    """The genome cut into its layers (``W1, b1`` None without a hidden layer)."""
    f, h, w = n_features(genome.n_colours), genome.hidden, genome.weights
    if h == 0:
        return None, None, w[:2 * f].reshape(2, f), w[2 * f:]
    a = h * f
    return (w[:a].reshape(h, f), w[a:a + h], w[a + h:a + h + 2 * h].reshape(2, h),
            w[a + 3 * h:])


def genome_factory(path: str) -> Callable[..., NeuralController]:
    """What builds the controllers of ``evolved:PATH`` (the registry's ``PREFIXED``): the
    genome read once per state of the file (its path, size and modification time), so the
    robots of a trial, and the trials of one process, share one read, and a rewritten file
    is read again."""
    p = Path(path)
    try:
        st = p.stat()
        stamp = (str(p.resolve()), st.st_size, st.st_mtime_ns)
    except OSError:
        stamp = (path, -1, -1)  # load_genome says what is wrong
    return _genome_factory_of(path, stamp)


@lru_cache(maxsize=32)
def _genome_factory_of(path: str, stamp: tuple[str, int, int]
                       ) -> Callable[..., NeuralController]:
    return partial(NeuralController, genome=load_genome(path))
