"""Validated configuration: every default is the paper's setup (see SPEC.md).

The configuration is a tree of pydantic models, one per part of the system. It loads from
TOML, accepts single-field overrides (``controller.colour_back_up.tau_match=0.3``) and dumps
back to TOML, so a stored ``config.toml`` repeats a trial exactly.

The built-in controllers' constants are typed sections of ``[controller]``. A plugin
controller (``control.registry``) declares its own parameters as a ``ControllerParams``
model, registered with it; its section ``[controller.<name>]`` is then validated by that
model like any built-in one, filled with its defaults when the plugin is selected, and
dumped with the rest, so a stored config names every parameter of the trial. Any other
section of ``[controller]`` is refused.

DESIGN: the config knows no controller. The registry, which imports this module, installs
the lookup from a name to its parameter model (``set_plugin_params_lookup``) when it is
imported, which happens whenever the package is (``patchsort/__init__.py`` imports the
simulation, which imports the registry); looking a plugin up imports it on first use, as
selecting it would.

Units: centimetres, seconds and radians, except fields named ``*_deg``, which are degrees.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal, TypeVar

import tomli_w
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ModelWrapValidatorHandler,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import InitErrorDetails, PydanticCustomError


class ConfigError(ValueError):
    """A user-facing configuration error: one line naming the field and what is allowed."""


#: the largest and the smallest non-zero magnitude of any float field: no length (cm), time
#: (s), speed, angle or coefficient of this simulator comes near either, and beyond them the
#: physics overflows (1e300 cm/s) or divides by nothing (a density of 5e-324)
MAGNITUDE_CAP = 1e6
MAGNITUDE_FLOOR = 1e-9


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False,
                              allow_inf_nan=False)

    @field_validator("*", mode="after")
    @classmethod
    def _physical_scale(cls, value: Any) -> Any:
        """Refuse floats of no physical scale (1e300 cm/s and a density of 5e-324 pass every
        bound but break the physics), in plain fields and in the layout's tuples."""
        items = value if isinstance(value, list | tuple) else [value]
        for v in items:
            for x in (v if isinstance(v, tuple) else (v,)):
                if isinstance(x, float) and not (x == 0 or MAGNITUDE_FLOOR <= abs(x)
                                                 <= MAGNITUDE_CAP):
                    raise ValueError(f"must be 0 or of size {MAGNITUDE_FLOOR:g} to "
                                     f"{MAGNITUDE_CAP:g}")
        return value


class TableConfig(_Section):
    """The table: the paper's stadium-shaped air-hockey table (paper III; construction from
    the authors' code), or the rounded square of the authors' later code (Swarm Intelligence
    2014). Both are rounded rectangles: the stadium's corners are half its width."""

    shape: Literal["stadium", "rounded_square"] = Field(
        "stadium", description="stadium: length x width, round ends (paper; the code's "
        "src/arena/OvalEnclosure.java); rounded_square: side x side, corners of "
        "corner_radius (the code's RoundedRectangleEnclosure, the enclosure its "
        "src/arena/Arena.java builds, the Swarm Intelligence 2014 arena)")
    length: float = Field(177.0, gt=0, description="stadium: overall length along x (paper)")
    width: float = Field(111.0, gt=0, description="stadium: overall width along y (paper)")
    side: float = Field(187.0, gt=0, description="rounded_square: overall side (code: "
                        "src/arena/RoundedRectangleEnclosure.java, WIDTH = HEIGHT = "
                        "scale * 187.0 cm, property RoundedRectangleEnclosure.scale = 1)")
    corner_radius: float = Field(15.5, gt=0, description="rounded_square: radius of the "
                                 "corners (code: RoundedRectangleEnclosure.java, R = scale * "
                                 "15.5 cm)")
    wall_friction: float = Field(0.2, ge=0, description="friction of the rim (code)")
    wall_restitution: float = Field(0.0, ge=0, le=1, description="restitution of the rim (code)")
    wall_height: float = Field(5.0, gt=0, description="visible rim height (ours)")
    arc_segments: int = Field(48, ge=8, le=1024,
                              description="segments per rounded end (stadium) or corner")

    @model_validator(mode="after")
    def _stadium(self) -> TableConfig:
        if self.length < self.width:
            raise ValueError("table.length must be >= table.width (a stadium, long axis x)")
        if self.shape == "rounded_square" and 2 * self.corner_radius > self.side:
            raise ValueError(f"table.corner_radius: {self.corner_radius:g} must be at most "
                             f"half of table.side ({self.side / 2:g})")
        return self

    @property
    def end_radius(self) -> float:
        """Radius of the stadium's two rounded ends: half the width."""
        return self.width / 2.0

    @property
    def end_centre(self) -> float:
        """x of the centres of the stadium's end circles (+-): 33 for the paper's table."""
        return self.length / 2.0 - self.end_radius

    @property
    def size_x(self) -> float:
        """Overall extent along x, either shape."""
        return self.length if self.shape == "stadium" else self.side

    @property
    def size_y(self) -> float:
        """Overall extent along y, either shape."""
        return self.width if self.shape == "stadium" else self.side

    @property
    def corner(self) -> float:
        """Radius of the rim's rounded parts: the stadium's ends, the square's corners."""
        return self.end_radius if self.shape == "stadium" else self.corner_radius

    @property
    def core(self) -> tuple[float, float]:
        """(x, y) of the corner circles' centres (+-): (33, 0) for the paper's stadium."""
        if self.shape == "stadium":
            return self.end_centre, 0.0
        half = self.side / 2.0 - self.corner_radius
        return half, half

    @property
    def diameter(self) -> float:
        """The table's diameter, the longest chord: corner circle to opposite corner circle."""
        cx, cy = self.core
        return 2.0 * (math.hypot(cx, cy) + self.corner)

    @property
    def size_field(self) -> str:
        """The field that sets the table's narrow side (for messages)."""
        return "table.width" if self.shape == "stadium" else "table.side"


class PuckConfig(_Section):
    """The pucks to be sorted (paper: 6.3 cm air-hockey pucks, 3 colours x 10)."""

    diameter: float = Field(6.3, gt=0, description="paper")
    height: float = Field(0.6, gt=0, description="ours")
    density: float = Field(5.0, gt=0, description="code")
    friction: float = Field(0.2, ge=0, description="code")
    restitution: float = Field(0.0, ge=0, le=1, description="code")
    colours: list[str] = Field(
        default_factory=lambda: ["red", "green", "pink"], min_length=1, max_length=8,
        description="puck colour names; label code 4 + index (paper)")
    per_colour: int = Field(10, ge=0, le=500, description="pucks of each colour (paper)")
    colour_diameter: float | None = Field(
        None, gt=0, description="None: the whole puck, side too, shows its colour (the "
        "paper's simulator); else only a disc this wide centred on the top does, the rest "
        "of the top and the side are white and read as floor (the real air-hockey pucks: "
        "4.6 of 6.3 cm, measured off the SRV-1 photos, docs/fidelity/segment.md)")

    @property
    def radius(self) -> float:
        return self.diameter / 2.0

    @property
    def colour_radius(self) -> float:
        """Radius of the coloured disc on the top; 0 when the whole puck is coloured."""
        return 0.0 if self.colour_diameter is None else self.colour_diameter / 2.0

    @property
    def count(self) -> int:
        return self.per_colour * len(self.colours)

    @model_validator(mode="after")
    def _unique(self) -> PuckConfig:
        if len(set(self.colours)) != len(self.colours):
            raise ValueError("pucks.colours must be distinct names")
        if self.colour_diameter is not None and self.colour_diameter > self.diameter:
            raise ValueError(f"pucks.colour_diameter ({self.colour_diameter:g}) must be at "
                             f"most pucks.diameter ({self.diameter:g})")
        for name in self.colours:
            if not name.isidentifier():
                raise ValueError(f"pucks.colours: {name!r} must be a plain word "
                                 "(letters, digits, _)")
        return self


class RobotConfig(_Section):
    """SRV-1 tracked robots with the authors' circular gripper pocket (paper III; code)."""

    count: int = Field(3, ge=0, le=64, description="number of robots")
    length: float = Field(12.5, gt=0, description="hull length (paper: the SRV-1's 12.5 x "
                          "10.8; the code's hull is 15.1 x 11.4, its gripper outside it)")
    width: float = Field(10.8, gt=0, description="hull width (paper)")
    height: float = Field(10.0, gt=0, description="hull height (ours)")
    density: float = Field(5.0, gt=0, description="hull and gripper density per cm^2 (code)")
    friction: float = Field(0.2, ge=0, description="hull friction (code)")
    camera_setback: float = Field(
        2.52, ge=0, description="camera this far behind the hull's front edge (code: the "
        "body origin is the camera, the main hull ends 2.52 ahead of it)")
    gripper_radius: float = Field(3.6, gt=0, description="radius of the gripper pocket's "
                                  "arc and of the bow disc (code)")
    gripper_offset: float = Field(6.12, gt=0, description="pocket centre ahead of the "
                                  "camera (code)")
    gripper_mouth_deg: float = Field(65.0, gt=0, lt=90, description="the arc spans this to "
                                     "360 - this degrees: open at the front (code)")
    gripper_height: float = Field(2.0, gt=0, description="height of the gripper's sides as "
                                  "other cameras see them, as ROBOT (ours; SPEC: a robot's "
                                  "gripper is ROBOT; the code hides grippers from cameras)")
    shoulder_inner: float = Field(4.5, gt=0, description="inner y of the shoulder wedges at "
                                  "the hull's front edge (code)")
    max_speed: float = Field(20.0, gt=0, description="settled forward speed at full command "
                             "(code: its force and damping settle at about 20 cm/s)")
    max_turn_rate: float = Field(1.46, gt=0, description="settled turn rate at full command "
                                 "(code: 180 degrees in about 10 control steps)")

    @model_validator(mode="after")
    def _gripper(self) -> RobotConfig:
        if self.gripper_offset - self.gripper_radius < self.camera_setback - 1e-9:
            raise ValueError("robots.gripper_offset - gripper_radius must be >= "
                             "camera_setback: the pocket lies ahead of the hull")
        if not self.gripper_radius < self.shoulder_inner < self.width / 2:
            raise ValueError("robots.shoulder_inner must lie between gripper_radius and "
                             "width / 2")
        return self


class PhysicsConfig(_Section):
    """Time stepping and floor friction (JBox2D 2.1.2 semantics, converted for Chipmunk)."""

    dt: float = Field(1.0 / 14.0, gt=0, le=1.0, description="physics step, s (code)")
    substeps: int = Field(3, ge=1, le=100, description="physics steps per control step (code)")
    linear_damping: float = Field(10.0, ge=0, description="Box2D linear damping (code)")
    angular_damping: float = Field(10.0, ge=0, description="Box2D angular damping (code)")
    damping_law: Literal["jbox2d_2_1", "box2d"] = Field(
        "jbox2d_2_1", description="jbox2d_2_1: v *= clamp(1 - dt c, 0, 1) per step, as the "
        "JBox2D 2.1.2.2 the code pins (ivy.xml); box2d: v /= 1 + dt c, the later law")
    iterations: int = Field(10, ge=1, le=100, description="Chipmunk solver iterations (ours: "
                            "the contact study in docs/fidelity/physics.md)")
    engine_substeps: int = Field(
        2, ge=1, le=32,
        description="Chipmunk steps per physics step (ours: the contact study, "
        "docs/fidelity/physics.md: one step lets pushed pucks overlap 2-3x more than JBox2D's "
        "100 position iterations would); the damping is applied in the first, so settled "
        "speeds and the velocity law are exact for any value")
    collision_bias: float = Field(
        (1.0 - 0.1) ** 60, gt=0, lt=1, description="Chipmunk: overlap left after 1 s of "
        "correction (Chipmunk's default; the contact study found smaller values no help)")
    collision_slop: float = Field(0.1, ge=0, description="Chipmunk: overlap allowed, cm "
                                  "(Chipmunk's default)")
    broadphase: Literal["tree", "hash"] = Field(
        "hash", description="Chipmunk's index of the shapes that finds candidate contacts: "
        "its spatial hash of hash_cell cells or its bounding-box tree (pymunk's default, "
        "used before 2026-12-22); the same contacts in another order, the hash's physics "
        "22-26 % cheaper with the same overlap (ours: the contact study, "
        "docs/fidelity/physics.md, Broadphase)")
    hash_cell: float = Field(10.0, gt=0, le=200.0, description="cm: cell of the spatial "
                             "hash (ours: the contact study, docs/fidelity/physics.md; "
                             "cells of 10 to 20 cm time alike, 5 cm is slower)")
    hash_cells: int = Field(500, ge=1, le=1_000_000, description="cells of the spatial "
                            "hash table (ours: the contact study, docs/fidelity/physics.md; "
                            "2,000 is no faster)")
    sleep_time: float = Field(
        0.0, ge=0,
        description="s a body must stay idle before it sleeps; 0 (the default) never: the "
        "code disables sleeping (World(gravity, false), allowSleep = false); an opt-in "
        "speed option, its effect measured in docs/sensitivity")
    sleep_speed: float = Field(
        0.01, ge=0,
        description="cm/s: while sleeping is on, a body is idle while its kinetic energy "
        "(spin included) is below that of moving at this speed (Box2D's linear sleep "
        "tolerance, 0.01 world units/s)")


class ColourModelConfig(_Section):
    """Colour segmentation of real photos (``camera.segment``): Lab centroids per class.

    Not read by a simulated trial (the renderer gives labels directly); ``patchsort
    perceive`` reads it, ``patchsort fit-colours`` writes it.
    """

    centroids: dict[str, tuple[float, float, float]] = Field(
        description="CIELAB (D65) centroid per class: floor, wall, robot or a puck colour "
        "of pucks.colours (ours: fit by patchsort fit-colours)")
    tolerance: float = Field(gt=0, le=300, description="Delta E (CIE76) within which a "
                             "pixel takes its nearest centroid's class (chosen by the fit)")
    fallback: Literal["floor", "wall", "masked"] = Field(
        "floor", description="class of a pixel no centroid is within tolerance of")


#: largest camera image, pixels: a 1920 x 1208 camera's tables take about 0.8 GB
MAX_CAMERA_PIXELS = 5_000_000


class CameraConfig(_Section):
    """The forward fisheye camera (SPEC 2: fit to the public SRV-1 calibration data)."""

    model: Literal["kannala_brandt", "ocamcalib"] = Field(
        "kannala_brandt", description="lens model: our fit to the SRV-1 data, or a file")
    width: int = Field(160, ge=16, le=4096, description="pixels")
    height: int = Field(120, ge=12, le=4096, description="pixels")
    focal: float = Field(56.6, gt=0, description="f in px/rad at 160 px wide (scaled with "
                         "width); ours: refit to the SRV-1 grid data with the camera as the "
                         "robot's origin, as the code takes it (docs/fidelity/camera.md)")
    k1: float = Field(-0.049, description="Kannala-Brandt theta^3 coefficient (ours: refit)")
    fov_deg: float = Field(187.0, gt=0, lt=360, description="image circle, degrees (paper)")
    mount_height: float = Field(8.24, gt=0, description="camera height above the floor "
                                "(ours: refit)")
    pitch_deg: float = Field(2.6, ge=-90, le=90, description="downward pitch, degrees "
                             "(ours: refit)")
    ocamcalib_file: str | None = Field(None, description="calib_results.txt for model=ocamcalib")
    principal_point: tuple[float, float] | None = Field(
        (79.5, 54.4), description="Kannala-Brandt (col, row) at 160 px wide (ours: refit, the "
        "column kept on the image centre); None: the image centre")
    gripper_sample_radius: float = Field(
        0.5, gt=0, le=3.0, description="cm on a held puck's top sampled for the carried "
        "colour (self_view = code)")
    self_view: Literal["code", "held_puck"] = Field(
        "code", description="the camera's view of its own gripper. code: the pocket's "
        "image is hidden but for the disc on a held puck's top that every held puck covers "
        "(the code's 2-D gripper; it hides the held puck's near side); held_puck: the whole "
        "image of a puck at the pocket's back shows, top and side down to its bottom edge, "
        "as on the real robots, and the carried colour is read over all of it (ours: the "
        "real gripperHole masks, docs/fidelity/selfview.md)")
    colour_model: ColourModelConfig | None = Field(
        None, description="colour model of photos for patchsort perceive (patchsort "
        "fit-colours writes one); None: pictures are read in our renders' colour view. "
        "Trials never read it")

    @model_validator(mode="after")
    def _file(self) -> CameraConfig:
        if self.width * self.height > MAX_CAMERA_PIXELS:
            raise ValueError(f"camera.width x camera.height: {self.width} x {self.height} is "
                             f"{self.width * self.height:,} pixels; allowed at most "
                             f"{MAX_CAMERA_PIXELS:,} (a camera's tables take about 350 bytes "
                             "a pixel)")
        if self.model == "ocamcalib" and not self.ocamcalib_file:
            raise ValueError("camera.ocamcalib_file is required when camera.model = 'ocamcalib'")
        return self

    @property
    def scale(self) -> float:
        """Width relative to the paper's 160 px: the Kannala-Brandt focal length and
        principal point, given at 160 px wide, scale with it (square pixels; any aspect)."""
        return self.width / 160.0


class EscapeConfig(_Section):
    k: float = Field(0.1, ge=0, description="trigger probability per unit robot fraction (paper)")
    duration: int = Field(60, ge=1, description=(
        "t_e, control steps the random move is held blind (paper). The paper never gives a "
        "step's length: at the code's 3/14 s, 60 steps are a 12.9 s drive of up to 2.6 m "
        "that sweeps through clusters. The code's EscapeOthersBehaviour holds 6 steps: a "
        "sorted table then keeps 91 % instead of 75 %, but PROXIMAL sorts as well as SEEKER "
        "and the paper's contrast is lost (docs/sensitivity/report.md)"))
    max_forward: float = Field(1.0, ge=0, le=1, description="random forward command drawn "
                               "uniform in [-this, this] (SPEC: full command)")
    max_turn: float = Field(1.0, ge=0, le=1, description="random turn command drawn uniform "
                            "in [-this, this] (SPEC: full command)")


class ColourBackUpConfig(_Section):
    bz_width: int = Field(50, ge=1, le=160, description="BZ width, px of the paper's camera "
                          "(code). BZ is the floor these pixels image, about 9-18 cm ahead of "
                          "the camera; any camera's BZ is the pixels that see that floor "
                          "(camera/zones.py)")
    bz_row_start: int = Field(76, ge=0, le=119, description="first BZ row of the paper's "
                              "160 x 120 camera (code)")
    bz_row_end: int = Field(90, ge=0, le=119, description="last BZ row of the paper's camera, "
                            "inclusive (code)")
    tau_match: float | None = Field(
        None, gt=0, lt=1, description="None: derived from the camera (one puck wholly in BZ)"
    )
    tau_no_match: float | None = Field(None, gt=0, le=1, description="None: 2 * tau_match")
    forward_steps: int = Field(3, ge=0, description="deposit cycle: forward (code)")
    backup_steps: int = Field(5, ge=0, description="deposit cycle: back up (code)")
    turn_min_deg: float = Field(90.0, ge=0, le=360, description="paper")
    turn_max_deg: float = Field(270.0, ge=0, le=360, description="paper")
    drive: float = Field(1.0, gt=0, le=1, description="deposit cycle: forward and back-up "
                         "command (ours: full)")
    turn: float = Field(1.0, gt=0, le=1, description="turn command of the cycles' on-the-spot "
                        "turn; its steps follow from the angle and robots.max_turn_rate (ours)")
    turn_forward: float = Field(0.0, ge=0, le=1, description="forward command during that "
                                "turn (code: 0, a pure spin; the pocket keeps a held puck)")

    @model_validator(mode="after")
    def _ranges(self) -> ColourBackUpConfig:
        if self.bz_row_end < self.bz_row_start:
            raise ValueError("colour_back_up.bz_row_end must be >= bz_row_start")
        if self.turn_max_deg < self.turn_min_deg:
            raise ValueError("colour_back_up.turn_max_deg must be >= turn_min_deg")
        return self


class SteerAwayConfig(_Section):
    robot_zone_radius: float = Field(20.0, gt=0, description="cm (code)")
    wall_zone_radius: float = Field(6.0, gt=0, description="cm (code)")
    zone_offset: float = Field(16.0, ge=0, description="zone centres ahead of the camera, cm "
                               "(code: Robot.java draws the CRV paper's zones at SRV_LENGTH / "
                               "2 + 5 from the body origin, the camera, in a commented-out "
                               "block)")
    forward: float = Field(0.5, ge=-1, le=1, description="forward command while steering")
    big_turn_probability: float = Field(0.05, ge=0, le=1, description="paper (code: 0.01)")
    big_turn_max_steps: int = Field(10, ge=0, description="big turn lasts 0..this steps")
    turn: float = Field(1.0, gt=0, le=1, description="turn command while steering and in "
                        "the big turn (ours: full)")
    big_turn_forward: float = Field(0.0, ge=0, le=1, description="forward command in the big "
                                    "turn (code: 0, a pure spin)")


class ColourSeekConfig(_Section):
    robot_filter_px: float = Field(10.0, ge=0, description="drop blobs this close to ROBOT, "
                                   "px of the paper's camera (code): an angle, scaled by a "
                                   "lens's px per radian (camera/zones.py)")
    hysteresis_px: float = Field(10.0, ge=0, description="max target shift between frames, px "
                                 "of the paper's camera (code), scaled as robot_filter_px")
    saturation_deg: float = Field(90.0, gt=0, le=180, description="bearing of full torque")
    forward: float = Field(1.0, ge=-1, le=1, description="forward command while seeking")


class WanderConfig(_Section):
    turn_probability: float = Field(0.02, ge=0, le=1, description="chance per step of a turn")
    turn_max_steps: int = Field(10, ge=1, description="a turn lasts 1..this steps")


_BHD = "BHDController.java"
_PS = "ProbSeekController.java"
_CC = "CacheConsController.java"
_TURN_MIN = ("turn after a deposit lasts at least this many steps, toward the freer side (code "
             "{}: TURNTIME_MIN = Robot.ONE_EIGHTY_TIME / 2)")
_TURN_MAX = ("... and at most this many, uniform (code {}: Robot.ONE_EIGHTY_TIME = 10 steps "
             "per half turn, Robot.java)")


class ClustersConfig(_Section):
    """How the code's controllers see clusters (src/localmap/LocalMap.java), from blobs;
    pucks count inside the local map's area (``controller.vfh.map_forward``, ``map_side``)."""

    link_diameters: float = Field(
        1.5, gt=0, description="pucks closer than this many diameters are one cluster (code: "
        "LocalMap.CLUSTER_DISTANCE_THRESHOLD = 1.5 * Puck.WIDTH in its commented definition; "
        "the live line reads 1.5, in cm, which joins no two pucks 6.3 cm apart; as "
        "metrics.link_distance)")
    turning_radius: float = Field(12.5, ge=0, description="a target inside either turning "
                                  "circle (centred this far left and right of the camera) is "
                                  "unreachable (code: LocalMap.isReachable, circleYr)")
    area_of_one: float | None = Field(
        None, gt=0, description="ground area of one puck's blob, cm^2; None: measured from "
        "the camera by range (camera.puck_area). A blob's puck count is its area over this "
        "(the code counts the centre dots of its DotPucks; our pucks are plain discs)")
    area_by_range: list[float] | None = Field(
        None, description="the lone-puck areas at 8, 9, ..., 40 cm from the camera, cm^2; "
        "None: measured from the camera when the trial starts (camera.puck_area); used when "
        "area_of_one is None")


class BHDConfig(_Section):
    """``bhd``: Beckers, Holland & Deneubourg (1994) clustering (code: BHDController.java)."""

    push_in_steps: int = Field(1, ge=0, description=f"steps pushing on after the carried "
                               f"puck meets a cluster (code {_BHD}: PUSH_IN_TIME)")
    backup_steps: int = Field(5, ge=0, description=f"steps backing up (code {_BHD}: "
                              "BACKUP_TIME)")
    turn_min_steps: int = Field(5, ge=0, description=_TURN_MIN.format(_BHD))
    turn_max_steps: int = Field(10, ge=0, description=_TURN_MAX.format(_BHD))
    obstacle_deg: float = Field(45.0, gt=0, le=90, description=f"path ahead blocked when "
                                f"VFH+ finds no direction or one over this (code {_BHD}: "
                                "Math.PI/4)")

    @model_validator(mode="after")
    def _turns(self) -> BHDConfig:
        if self.turn_max_steps < self.turn_min_steps:
            raise ValueError("controller.bhd.turn_max_steps must be >= turn_min_steps")
        return self


class ProbSeekConfig(_Section):
    """``probseek``: Deneubourg et al. (1991) pick-up and drop on visible cluster sizes
    (code: ProbSeekController.java, cluster/ExtremaSelector.java, cluster/Deneubourg.java)."""

    k1: float = Field(1.0, description=f"pick-up: the smallest visible cluster is targeted "
                      f"with probability (k1 / (k1 + size))^2; < 0: always (code {_PS}: K1, "
                      "ClusterTargetSelector.getProb)")
    k2: float = Field(8.0, description=f"deposit: the largest matching cluster with "
                      f"probability (size / (k2 + size))^2; < 0: always (code {_PS}: K2)")
    always_target_isolated: bool = Field(
        False, description="target a lone smallest puck without the draw (code "
        f"{_PS}: ALWAYS_TARGET_ISOLATED, off: it reads the key ProbSeekController.K2 with "
        "default false). Unused by the code too: the MemorySelector and PieSelector it imports")
    pick_up_steps: int = Field(20, ge=0, description=f"a pick-up attempt is given up after "
                               f"more steps than this (code {_PS}: PICK_UP_TIME)")
    placement_steps: int = Field(40, ge=0, description=f"a placement attempt likewise (code "
                                 f"{_PS}: PLACEMENT_TIME)")
    push_in_steps: int = Field(1, ge=0, description=f"code {_PS}: PUSH_IN_TIME")
    backup_steps: int = Field(5, ge=0, description=f"code {_PS}: BACKUP_TIME")
    turn_min_steps: int = Field(5, ge=0, description=_TURN_MIN.format(_PS))
    turn_max_steps: int = Field(10, ge=0, description=_TURN_MAX.format(_PS))
    prediction_distance: float = Field(10.0, gt=0, description=f"a target is kept while a "
                                       f"puck lies this close to its last place, cm (code "
                                       f"{_PS}: PREDICTION_DISTANCE_SQD = 10 * 10)")
    wander_sd: float = Field(0.5, ge=0, description=f"rad, s.d. of the Gaussian heading "
                             f"noise handed to VFH+ while scanning (code {_PS}: ST_DEV)")

    @model_validator(mode="after")
    def _turns(self) -> ProbSeekConfig:
        if self.turn_max_steps < self.turn_min_steps:
            raise ValueError("controller.probseek.turn_max_steps must be >= turn_min_steps")
        return self


class CacheConsConfig(_Section):
    """``cachecons``: Cache Consensus (Vardy, Vorobyev & Banzhaf 2014; code:
    CacheConsController.java)."""

    k1: float = Field(1.0, description=f"pick-up probability constant (code {_CC}: K1)")
    k2: float = Field(8.0, description=f"code {_CC}: K2, read but unused: a carrier homes on "
                      "its cache instead of drawing a deposit")
    pick_up_steps: int = Field(20, ge=0, description=f"code {_CC}: PICK_UP_TIME")
    push_in_steps: int = Field(1, ge=0, description=f"code {_CC}: PUSH_IN_TIME")
    backup_steps: int = Field(5, ge=0, description=f"code {_CC}: BACKUP_TIME")
    exile_steps: int = Field(20, ge=0, description=f"steps driving away from the cache after "
                             f"a deposit (code {_CC}: EXILE_TIME)")
    spit_out_steps: int = Field(10, ge=0, description=f"steps backing out a puck of a colour "
                                f"with no cache (code {_CC}: SPIT_OUT_TIME; "
                                "CacheConsensusBehaviour.java: 20)")
    prediction_distance: float = Field(10.0, gt=0, description=f"cm (code {_CC}: "
                                       "PREDICTION_DISTANCE_SQD = 10 * 10)")
    wander_sd: float = Field(0.5, ge=0, description=f"rad (code {_CC}: ST_DEV)")
    cache_selection: Literal["relative", "relative_forget", "prob_relative",
                             "prob_absolute"] = Field(
        "relative", description=f"when the largest visible cluster becomes the cache "
        f"(code {_CC}: CACHE_SELECTION_OPTION): relative, when larger than the remembered "
        "cache; relative_forget, also forgetting every cache with forget_probability per "
        "step; prob_relative, with probability ((size - remembered) / (k_relative + ...))^2; "
        "prob_absolute, with (size / (k_absolute + size))^2")
    k_absolute: float = Field(40.0, description=f"code {_CC}: K_ABSOLUTE (prob_absolute only)")
    k_relative: float = Field(8.0, description=f"code {_CC}: K_RELATIVE (prob_relative only)")
    forget_probability: float = Field(0.001, ge=0, le=1, description=f"code {_CC}: "
                                      "FORGET_PROB (relative_forget only)")
    cache_separation: Literal["accept_larger", "accept_isolated", "nullify_old",
                              "ignore"] = Field(
        "accept_larger", description=f"other colours' caches near a new one (code {_CC}: "
        "CACHE_SEPARATION_OPTION): accept_larger, the new cache must be larger than every "
        "remembered one within separation_distance, which are then forgotten; "
        "accept_isolated, none may be near; nullify_old, the near ones are forgotten; "
        "ignore")
    separation_distance: float = Field(50.0, ge=0, description=f"cm (code {_CC}: "
                                       "HOME_SEPARATION_DISTANCE)")
    ignore_pucks: bool = Field(False, description=f"VFH+ ignores pucks (code {_CC}: "
                               "IGNORE_PUCKS, for ECAL 2013; unused by default, like its "
                               "preset caches and PRESET_ROW_HEIGHT)")
    pose: Literal["odometry"] = Field(
        "odometry", description="where the robot's pose for its cache points comes from: "
        "dead reckoning of its own commands (ours, camera-free; the code reads SimAPS, "
        "the simulator's true pose)")


class VFHConfig(_Section):
    """VFH+ obstacle avoidance over the camera's local map, as the authors' later code steers
    its BHD, ProbSeek and Cache Consensus controllers (PuckSwarm src/localmap/VFHPlus.java,
    LocalMap.java; Ulrich and Borenstein 1998). Frame: the camera's, x forward, y left."""

    cell_size: float = Field(1.0, gt=0, description="local map cell, cm (code: LocalMap."
                             "CELL_SIZE)")
    map_forward: float = Field(35.6, gt=0, description="the map reaches this far ahead of the "
                               "camera, cm (code: the extent of its grid calibration, "
                               "data/srv1/grid_calib/192.168.0.114/phase2_160x120.csv, Xr <= "
                               "35.57; LocalMap sizes its grid by it)")
    map_side: float = Field(30.5, gt=0, description="and this far to either side, cm (code: "
                            "that file's |Yr| <= 30.48)")
    sectors: int = Field(73, ge=3, le=721, description="polar histogram sectors over -90..90 "
                         "degrees, odd so one is straight ahead (code: VFHPlus.N = 72 + 1)")
    magnitude_range: float = Field(
        math.sqrt(100.0**2 / 3.0), gt=0, description="cells' magnitude falls from 1 to 0 at "
        "this distance, cm (code: VFHPlus.A = 1, B = 1 / MAX_SENSED_DISTANCE_SQD, "
        "MAX_SENSED_DISTANCE_SQD = 100^2 / 3)")
    safety_gamma: float = Field(2.0, ge=0, description="obstacle enlargement radius, cm (code: "
                                "VFHPlus.SAFETY_DISTANCE_GAMMA)")
    safety_mask: float = Field(5.0, ge=0, description="clearance of the turning circles, cm "
                               "(code: VFHPlus.SAFETY_DISTANCE_MASK)")
    tau_lo: float = Field(0.7, ge=0, description="binary histogram: free below (code: "
                          "VFHPlus.TAU_LO)")
    tau_hi: float = Field(0.85, ge=0, description="binary histogram: blocked above; between "
                          "the two a sector keeps its last value (code: VFHPlus.TAU_HI)")
    s_max: int = Field(8, ge=1, description="openings of this many sectors or more are wide "
                       "(code: VFHPlus.S_MAX)")
    mu_target: float = Field(5.0, ge=0, description="cost weight: away from the target (code: "
                             "VFHPlus.MU_1 of a goal-directed VFHPlus, as every controller "
                             "builds it: new VFHPlus(localMap, true))")
    mu_ahead: float = Field(2.0, ge=0, description="cost weight: away from straight ahead "
                            "(code: VFHPlus.MU_2)")
    mu_last: float = Field(3.0, ge=0, description="cost weight: away from the last choice "
                           "(code: VFHPlus.MU_3)")
    turn_radius: float = Field(12.5, gt=0, description="turning circles' radius, cm (code: "
                               "VFHPlus.computeMasked, 'approximate turning radius')")
    turn_centre_back: float = Field(6.5, ge=0, description="turning circles' centres this far "
                                    "behind the camera, cm (code: computeMasked, 'camera "
                                    "lies 6.5 cm ahead of the robot's center'; ours: 3.73)")

    @field_validator("sectors")
    @classmethod
    def _odd(cls, value: int) -> int:
        if value % 2 == 0:
            raise ValueError("must be odd (one sector straight ahead)")
        return value

    @model_validator(mode="after")
    def _taus(self) -> VFHConfig:
        if self.tau_lo > self.tau_hi:
            raise ValueError("controller.vfh.tau_lo must be <= tau_hi")
        return self


class ControllerParams(_Section):
    """The base of a plugin controller's parameter model: its section ``[controller.<name>]``.

    Subclass it with pydantic fields (``Field(default, ge=..., description=...)``) and
    register it with the controller (``register_controller(name, factory, params=Model)``,
    ``register_behaviours(..., params=Model)``, or a class attribute ``Params`` on the
    ``Controller`` subclass or factory an entry point names). It validates as the built-in
    sections do: unknown fields refused, no inf or NaN, floats of physical scale, and a bad
    value is one line naming the field (``controller.<name>.<field>: ...``). Every field
    needs a default: a plugin selected without a section runs with its defaults.
    """


P = TypeVar("P", bound=ControllerParams)

#: finds the parameter model of the registered controller of a name; None for a built-in,
#: a name not registered or a controller without parameters; raises ``ConfigError`` when the
#: plugin fails to load. ``control.registry`` installs its own (``controller_params``).
ParamsLookup = Callable[[str], "type[ControllerParams] | None"]


def _no_plugins(name: str) -> type[ControllerParams] | None:
    """The lookup before the registry installs its own: no plugin has parameters."""
    return None


_params_lookup: ParamsLookup = _no_plugins

#: how a section name of a plugin's parameters must look: a TOML bare key without dots, so
#: it is ``[controller.<name>]`` in a file and ``controller.<name>.<field>`` in ``--set``
PLUGIN_SECTION = re.compile(r"[A-Za-z0-9_-]+")


def set_plugin_params_lookup(lookup: ParamsLookup) -> None:
    """Install how the config finds a plugin controller's parameter model by name (the
    registry does, when it is imported)."""
    global _params_lookup
    _params_lookup = lookup


def plugin_params_model(name: str) -> type[ControllerParams] | None:
    """The parameter model of the controller ``name`` (None: a built-in, an unknown name or
    no parameters). Raises ``ConfigError`` if that plugin fails to load."""
    if name in ControllerConfig.model_fields:
        return None  # a built-in section's name is never a plugin's
    return _params_lookup(name)


class ControllerConfig(_Section):
    """Which controller the robots run and the constants of every behaviour (SPEC 3).

    Besides the built-in sections below it holds the sections of plugin controllers that
    declare parameters (``ControllerParams``), one per plugin name, as extra fields: those
    given in the config, and the selected plugin's with its defaults when none is given.
    Read them with ``plugin_params``.
    """

    # extra fields are the plugins' sections only: _plugin_sections refuses any other
    model_config = ConfigDict(extra="allow", validate_assignment=True, frozen=False,
                              allow_inf_nan=False)

    name: str = Field("seeker", min_length=1, description="registered controller name "
                      "(the paper's method; proximal, wander)")
    straight_forward: float = Field(1.0, ge=-1, le=1, description="forward command when no "
                                    "behaviour is ready (SPEC: full speed)")
    escape: EscapeConfig = Field(default_factory=EscapeConfig)
    colour_back_up: ColourBackUpConfig = Field(default_factory=ColourBackUpConfig)
    steer_away: SteerAwayConfig = Field(default_factory=SteerAwayConfig)
    colour_seek: ColourSeekConfig = Field(default_factory=ColourSeekConfig)
    wander: WanderConfig = Field(default_factory=WanderConfig)
    vfh: VFHConfig = Field(default_factory=VFHConfig)
    clusters: ClustersConfig = Field(default_factory=ClustersConfig)
    bhd: BHDConfig = Field(default_factory=BHDConfig)
    probseek: ProbSeekConfig = Field(default_factory=ProbSeekConfig)
    cachecons: CacheConsConfig = Field(default_factory=CacheConsConfig)

    @model_validator(mode="wrap")
    @classmethod
    def _plugin_sections(cls, data: Any,
                         handler: ModelWrapValidatorHandler[ControllerConfig]
                         ) -> ControllerConfig:
        """Validate the sections that are not built-in fields by their plugins' models
        (errors located at ``<name>.<field>``, as pydantic locates the built-ins'), refuse
        any section no registered plugin declares, and add the selected plugin's defaults
        when its section is not given."""
        if not isinstance(data, dict):
            return handler(data)  # an instance: already validated
        fields = cls.model_fields
        given = {k: v for k, v in data.items() if k not in fields}
        models: dict[str, type[ControllerParams]] = {}
        errors: list[InitErrorDetails] = []
        for key, value in given.items():
            model = _section_model(key, value, errors)
            if model is not None:
                models[key] = model
        if errors:
            raise ValidationError.from_exception_data(cls.__name__, errors)
        result = handler({k: v for k, v in data.items() if k in fields})
        sections: dict[str, Any] = {}
        for key, model in models.items():
            try:
                sections[key] = model.model_validate(given[key])
            except ValidationError as err:
                errors.extend(InitErrorDetails(type=_error_type(e), loc=(key, *e["loc"]),
                                               input=e["input"], ctx=e.get("ctx", {}))
                              for e in err.errors())
        if errors:
            raise ValidationError.from_exception_data(cls.__name__, errors)
        if result.name not in sections:
            selected = _selected_model(result.name)
            if selected is not None:
                sections[result.name] = selected()
        result.__pydantic_extra__ = sections
        return result

    @property
    def plugin_sections(self) -> dict[str, ControllerParams]:
        """The plugin controllers' sections this config holds, by name."""
        return dict(self.__pydantic_extra__ or {})

    def plugin_params(self, model: type[P], name: str | None = None) -> P:
        """The validated parameters of the plugin controller ``name`` (default: the selected
        one, ``self.name``), as its model ``model``: what a plugin's factory or behaviours
        read, e.g. ``config.controller.plugin_params(TimidParams).shyness``.

        Raises:
            ConfigError: the config holds no such section (it was validated before the
                plugin was registered with its parameters), or one of another model.
        """
        name = self.name if name is None else name
        params = self.plugin_sections.get(name)
        if params is None:
            raise ConfigError(f"controller.{name}: not in this config; register the "
                              f"controller {name!r} with its parameters before the config "
                              "is validated (Config.with_overrides validates it anew)")
        if not isinstance(params, model):
            raise ConfigError(f"controller.{name}: holds {type(params).__name__}, not "
                              f"{model.__name__}")
        return params


def _section_model(key: str, value: Any, errors: list[InitErrorDetails]
                   ) -> type[ControllerParams] | None:
    """The parameter model of a ``[controller.<key>]`` section, or None with an error
    appended: no registered plugin declares that section, or the plugin fails to load."""
    try:
        model = plugin_params_model(key)
    except ConfigError as err:
        message = str(err).removeprefix("controller.name: ")
        errors.append(InitErrorDetails(type=PydanticCustomError("plugin_error", "{message}",
                                                                {"message": message}),
                                       loc=(key,), input=value))
        return None
    if model is None:
        errors.append(InitErrorDetails(type="extra_forbidden", loc=(key,), input=value))
    return model


def _selected_model(name: str) -> type[ControllerParams] | None:
    """The parameter model of the selected controller, if a plugin with parameters. A
    plugin that fails to load has none here: building its controller reports the failure
    (``control.registry.controller_factory``), with the trial's other errors."""
    try:
        return plugin_params_model(name)
    except ConfigError:
        return None


def _error_type(error: Any) -> Any:
    """A validation error's type as ``InitErrorDetails`` takes it back: a known type by name,
    a custom one (a model validator's message) rebuilt."""
    if error["type"] in ("value_error", "assertion_error"):
        return PydanticCustomError(error["type"], "{message}", {"message": error["msg"]})
    return error["type"]


class MetricsConfig(_Section):
    """How clusters are counted (paper III-B: a coarse grid, 8-connected)."""

    rule: Literal["grid", "distance"] = Field(
        "grid", description="grid: 8-connected cells of one diameter (paper); distance: "
        "per colour, connected components of centres closer than link_distance (the code's "
        "src/analysis/Analyze.java, by PositionList.getClusterStats and "
        "LocalMap.extractClusters)")
    link_distance: float = Field(1.5, gt=0, description="distance rule: centres closer than "
                                 "this are linked, in link_units (1.5 diameters = 9.45 cm: "
                                 "the code's commented-out LocalMap.CLUSTER_DISTANCE_THRESHOLD "
                                 "= 1.5f * Puck.WIDTH)")
    link_units: Literal["diameters", "cm"] = Field(
        "diameters", description="units of link_distance; cm with link_distance 1.5 is the "
        "code's active src/localmap/LocalMap.java CLUSTER_DISTANCE_THRESHOLD = 1.5f (world "
        "units are cm, Puck.WIDTH = 6.3f), which Analyze.java applies to puck centres: it "
        "links no two pucks that do not overlap by 4.8 cm, so every puck is its own cluster")
    log_every: int = Field(100, ge=1, description="control steps between logged rows (code)")


class ExperimentConfig(_Section):
    steps: int = Field(60000, ge=0, description="control steps per trial (paper)")
    seed: int = Field(0, ge=0, lt=2**63, description="trial seed")


class LayoutConfig(_Section):
    """Explicit puck positions and robot poses instead of random placement."""

    pucks: list[tuple[float, float, str]] | None = Field(
        None, description="[x, y, colour] per puck instead of random placement")
    robots: list[tuple[float, float, float]] | None = Field(
        None, description="[x, y, heading_deg] per robot"
    )


class Config(_Section):
    """The whole configuration of one trial."""

    table: TableConfig = Field(default_factory=TableConfig)
    pucks: PuckConfig = Field(default_factory=PuckConfig)
    robots: RobotConfig = Field(default_factory=RobotConfig)
    physics: PhysicsConfig = Field(default_factory=PhysicsConfig)
    camera: CameraConfig = Field(default_factory=CameraConfig)
    controller: ControllerConfig = Field(default_factory=ControllerConfig)
    metrics: MetricsConfig = Field(default_factory=MetricsConfig)
    experiment: ExperimentConfig = Field(default_factory=ExperimentConfig)
    layout: LayoutConfig = Field(default_factory=LayoutConfig)

    @classmethod
    def paper(cls) -> Config:
        """The paper's setup: every default of SPEC.md."""
        return cls()

    @model_validator(mode="after")
    def _gripper_fits_pucks(self) -> Config:
        """A puck must pass the pocket's mouth, fit inside it, and cover the gripper-centre
        sample wherever it sits in the pocket (else no robot ever reads itself laden)."""
        r, rob = self.pucks.radius, self.robots
        mouth = 2 * rob.gripper_radius * math.sin(math.radians(rob.gripper_mouth_deg))
        hole = 2 * r - rob.gripper_radius
        if not (2 * r < mouth and r < rob.gripper_radius):
            raise ValueError(f"pucks.diameter: {self.pucks.diameter:g} must be below the "
                             f"gripper's mouth ({mouth:.2f}, from robots.gripper_radius and "
                             "gripper_mouth_deg) so a puck can enter the pocket")
        if hole < self.camera.gripper_sample_radius:
            raise ValueError(f"camera.gripper_sample_radius: {self.camera.gripper_sample_radius:g}"
                             f" must be at most 2 * puck radius - robots.gripper_radius "
                             f"({hole:.2f}), the part of the pocket every held puck covers")
        ph = self.physics
        if (ph.damping_law == "jbox2d_2_1"
                and max(ph.linear_damping, ph.angular_damping) * ph.dt >= 1.0):
            raise ValueError("physics.linear_damping and angular_damping times physics.dt "
                             "must be below 1 under damping_law jbox2d_2_1 (the damping "
                             "would stop every body in one step)")
        return self

    @model_validator(mode="after")
    def _colour_classes(self) -> Config:
        """A colour model's classes are floor, wall, robot and the config's puck colours."""
        model = self.camera.colour_model
        allowed = ("floor", "wall", "robot", *self.pucks.colours)
        for name in model.centroids if model is not None else ():
            if name not in allowed:
                raise ValueError(f"camera.colour_model.centroids: {name!r} is not one of "
                                 f"{', '.join(allowed)}")
        return self

    @model_validator(mode="after")
    def _room_on_the_table(self) -> Config:
        """Random placement draws points at least a robot's reach (a puck's radius) inside
        the rim; on a table narrower than twice that it never finds one."""
        t, rob = self.table, self.robots
        room, size, name = min(t.size_x, t.size_y) / 2.0, min(t.size_x, t.size_y), t.size_field
        camera_x = rob.length / 2 - rob.camera_setback
        reach = max(camera_x + rob.gripper_offset + rob.gripper_radius,
                    math.hypot(rob.length / 2, rob.width / 2))
        if self.layout.robots is None and rob.count and 2 * reach > room:
            raise ValueError(f"{name}: {size:g} leaves no room to place a "
                             f"robot: it must be at least {4 * reach:.1f} (4 x the robot's "
                             "reach from its centre, hull and gripper)")
        if self.layout.pucks is None and self.pucks.count and 2 * self.pucks.radius > room:
            raise ValueError(f"{name}: {size:g} leaves no room to place a "
                             f"puck: it must be at least {2 * self.pucks.diameter:g} "
                             "(2 x pucks.diameter)")
        return self

    @model_validator(mode="after")
    def _layout(self) -> Config:
        lay = self.layout
        if lay.pucks is not None:
            for i, (_, _, colour) in enumerate(lay.pucks):
                if colour not in self.pucks.colours:
                    raise ValueError(
                        f"layout.pucks[{i}]: colour {colour!r} is not one of "
                        f"pucks.colours {self.pucks.colours}"
                    )
        if lay.robots is not None and len(lay.robots) != self.robots.count:
            raise ValueError(
                f"layout.robots gives {len(lay.robots)} poses but robots.count is "
                f"{self.robots.count}"
            )
        return self

    # ---- TOML ----------------------------------------------------------------
    def to_toml(self) -> str:
        """The resolved config as TOML (None fields are left out, meaning 'default')."""
        return tomli_w.dumps(self.model_dump(mode="json", exclude_none=True))

    def save(self, path: str | Path) -> None:
        Path(path).write_text(self.to_toml())

    @classmethod
    def from_toml(cls, text: str, source: str = "config") -> Config:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise ConfigError(f"{source}: not valid TOML: {err}") from None
        return cls.from_dict(data, source)

    @classmethod
    def load(cls, path: str | Path) -> Config:
        p = Path(path)
        if not p.is_file():
            raise ConfigError(f"--config: no such file: {p}")
        return cls.from_toml(p.read_text(), source=str(p))

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "config") -> Config:
        try:
            return cls.model_validate(data)
        except ValidationError as err:
            raise ConfigError(f"{source}: {describe_error(err)}") from None

    def with_overrides(self, overrides: dict[str, Any]) -> Config:
        """A copy with dotted fields replaced, e.g. {"robots.count": 5}; validated.

        A field of a plugin controller's section the config does not hold yet
        (``controller.timid.shyness`` with another controller selected) opens that section
        with the plugin's defaults first, so ``--controller timid --set
        controller.timid.shyness=0.5`` works in either order."""
        data = self.model_dump(mode="python")
        for dotted, value in overrides.items():
            _open_plugin_section(data, dotted)
            set_dotted(data, dotted, value)
        return Config.from_dict(data, source="flags")


def parse_value(text: str) -> Any:
    """A field value given as text (``--set``, ``--grid``): a TOML value if the text
    parses as one (numbers, booleans, lists, quoted strings), else the text itself."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_sets(items: list[str]) -> dict[str, Any]:
    """``--set FIELD=VALUE`` flags as a dict of dotted overrides (values parsed as TOML)."""
    overrides: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set: {item!r} must look like FIELD=VALUE")
        key, value = item.split("=", 1)
        overrides[key.strip()] = parse_value(value.strip())
    return overrides


def _open_plugin_section(data: dict[str, Any], dotted: str) -> None:
    """Add the defaults of a plugin controller's section that ``dotted``
    (``controller.<name>.<field>``) reaches and ``data`` lacks; anything else is left for
    ``set_dotted`` to judge."""
    parts = dotted.split(".")
    controller = data.get("controller")
    if len(parts) < 3 or parts[0] != "controller" or not isinstance(controller, dict) \
            or parts[1] in controller:
        return
    model = plugin_params_model(parts[1])
    if model is not None:
        controller[parts[1]] = model().model_dump(mode="python")


def set_dotted(data: dict[str, Any], dotted: str, value: Any) -> None:
    """Set ``data[a][b][c] = value`` for ``dotted = "a.b.c"``; unknown names are errors."""
    parts = dotted.split(".")
    node: Any = data
    for i, key in enumerate(parts[:-1]):
        if not isinstance(node, dict) or key not in node:
            raise ConfigError(f"{'.'.join(parts[: i + 1])}: no such config section")
        node = node[key]
    if not isinstance(node, dict) or parts[-1] not in node:
        raise ConfigError(f"{dotted}: no such config field")
    node[parts[-1]] = value


def describe_error(err: ValidationError) -> str:
    """First validation error as one line: 'field.path: what is wrong'."""
    first = err.errors()[0]
    loc = ".".join(str(p) for p in first["loc"]) or "config"
    msg = first["msg"].removeprefix("Value error, ")
    extra = ""
    if first["type"] == "extra_forbidden":
        msg = "unknown field"
    if "input" in first and first["type"] not in ("extra_forbidden", "missing",
                                                  "plugin_error"):
        inp = first["input"]
        if not isinstance(inp, dict):
            extra = f" (got {inp!r})"
    return f"{loc}: {msg}{extra}"
