"""Robot specifications: what a TOML file in ``robots/`` says about one humanoid.

A spec names the URDF, the sole and trunk frames PlaCo needs, the foot rectangles
the balance controllers use (one for both feet, or one per foot), the foot
collision shapes a simulator should use, the
nominal CoM height, the step-length limit, the gait (:class:`GaitSpec`, every field
optional) and the initial posture. It is pure data: :func:`udewalk.robots.load_spec`
reads and validates it, and :func:`udewalk.robots.load_robot` turns it into models.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from udewalk._validation import finite, non_negative, positive
from udewalk.errors import InvalidParameterError, RobotSpecError

Vec3 = tuple[float, float, float]

#: Names of the frames every spec defines (and PlaCo's ``HumanoidRobot`` needs).
FRAME_NAMES = ("left_foot", "right_foot", "trunk")


@dataclass(frozen=True)
class UrdfSource:
    """Where the URDF comes from: exactly one of the two fields is set.

    Attributes:
        example_robot_data: Path relative to example-robot-data's ``robots/``
            folder (resolved with ``example_robot_data.getModelPath``), e.g.
            ``"talos_data/robots/talos_reduced.urdf"``.
        file: Absolute path of a URDF file (a spec gives it relative to its folder).
    """

    example_robot_data: str | None = None
    file: Path | None = None

    def __post_init__(self) -> None:
        if (self.example_robot_data is None) == (self.file is None):
            raise RobotSpecError(
                "urdf: give exactly one of `example_robot_data` or `file`, "
                f"got example_robot_data={self.example_robot_data!r}, file={self.file!r}"
            )


@dataclass(frozen=True)
class FrameSpec:
    """A frame fixed to a link of the URDF.

    Attributes:
        parent: Name of the URDF link the frame is attached to.
        xyz: Position of the frame in the parent link [m].
        rpy: Roll, pitch, yaw of the frame in the parent link [rad].
    """

    parent: str
    xyz: Vec3
    rpy: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not self.parent:
            raise RobotSpecError("parent: must be a non-empty link name")
        object.__setattr__(self, "xyz", _vec("xyz", self.xyz, 3))
        object.__setattr__(self, "rpy", _vec("rpy", self.rpy, 3))


@dataclass(frozen=True)
class BoxCollision:
    """A box foot collision shape for simulators.

    Attributes:
        size: Box edge lengths along the sole frame's x, y, z [m].
        offset: Box centre in the sole frame [m] (``size[2] / 2`` up puts its
            bottom face on the sole).
    """

    size: Vec3
    offset: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        size = _vec("size", self.size, 3)
        if min(size) <= 0.0:
            raise RobotSpecError(f"size: edges must be > 0, got {list(size)}")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "offset", _vec("offset", self.offset, 3))


@dataclass(frozen=True)
class SpheresCollision:
    """Foot collision spheres (typically one per sole corner) for simulators.

    Attributes:
        radius: Sphere radius [m].
        centers: Sphere centres in the sole frame [m] (``z = radius`` puts their
            lowest points on the sole).
    """

    radius: float
    centers: tuple[Vec3, ...]

    def __post_init__(self) -> None:
        radius = _positive("radius", self.radius)
        if len(self.centers) < 3:
            raise RobotSpecError(
                f"centers: need at least 3 spheres for a flat foot, got {len(self.centers)}"
            )
        centers = tuple(_vec(f"centers[{i}]", c, 3) for i, c in enumerate(self.centers))
        object.__setattr__(self, "radius", radius)
        object.__setattr__(self, "centers", centers)


FootCollision = BoxCollision | SpheresCollision


@dataclass(frozen=True)
class FootRectangle:
    """A sole's support rectangle in its sole frame.

    Attributes:
        length: Extent along the sole frame's x [m].
        width: Extent along the sole frame's y [m].
        offset: Centre of the rectangle in the sole frame (x, y) [m].
    """

    length: float
    width: float
    offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "length", _positive("length", self.length))
        object.__setattr__(self, "width", _positive("width", self.width))
        object.__setattr__(self, "offset", _vec("offset", self.offset, 2))

    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``((x_min, x_max), (y_min, y_max))`` in the sole frame [m]."""
        (ox, oy), hl, hw = self.offset, self.length / 2.0, self.width / 2.0
        return (ox - hl, ox + hl), (oy - hw, oy + hw)

    def intersection(self, other: FootRectangle) -> FootRectangle:
        """The rectangle inside both (each in its own sole frame).

        Raises:
            RobotSpecError: The two do not overlap.
        """
        (ax, bx), (ay, by) = self.bounds()
        (cx, dx), (cy, dy) = other.bounds()
        x0, x1, y0, y1 = max(ax, cx), min(bx, dx), max(ay, cy), min(by, dy)
        if x1 <= x0 or y1 <= y0:
            raise RobotSpecError(
                f"foot: the left and right rectangles {self} and {other} do not overlap in "
                "their sole frames"
            )
        return FootRectangle(x1 - x0, y1 - y0, ((x0 + x1) / 2.0, (y0 + y1) / 2.0))

    def centred(self) -> FootRectangle:
        """The largest rectangle centred on the sole frame inside this one.

        PlaCo's walk planner and planar contacts take a rectangle centred on the
        sole frame: an offset shrinks it by twice the offset along each axis.
        """
        (x0, x1), (y0, y1) = self.bounds()
        half_l, half_w = min(x1, -x0), min(y1, -y0)
        if half_l <= 0.0 or half_w <= 0.0:
            raise RobotSpecError(
                f"foot: the rectangle {self} does not contain its sole frame's origin, so no "
                "rectangle centred on the sole frame fits inside it"
            )
        return FootRectangle(2.0 * half_l, 2.0 * half_w)


@dataclass(frozen=True)
class FootSpec:
    """The feet's support rectangles and their simulator collision shapes.

    Either one rectangle serves both feet (``length``, ``width``, ``offset``:
    the TOML's ``[foot]``), or each foot has its own (``left``, ``right``: the
    TOML's ``[foot.left]`` and ``[foot.right]``, made by :meth:`of_sides`); then
    ``length``, ``width`` and ``offset`` are their :meth:`FootRectangle.intersection`
    (inside both, what code that takes one rectangle for both feet gets).

    Attributes:
        length: Rectangle length along the sole frame's x [m] (both feet).
        width: Rectangle width along the sole frame's y [m] (both feet).
        collision: Collision shape replacing the foot link's collision geometry
            in the simulator's URDF (both feet unless ``left_collision`` /
            ``right_collision`` are set).
        offset: Rectangle centre in the sole frame (x, y) [m].
        left: The left sole's own rectangle, or None (one rectangle for both).
        right: The right sole's own rectangle, or None.
        left_collision: The left foot's own collision shape, or None (``collision``).
        right_collision: The right foot's own collision shape, or None.
    """

    length: float
    width: float
    collision: FootCollision
    offset: tuple[float, float] = (0.0, 0.0)
    left: FootRectangle | None = None
    right: FootRectangle | None = None
    left_collision: FootCollision | None = None
    right_collision: FootCollision | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "length", _positive("length", self.length))
        object.__setattr__(self, "width", _positive("width", self.width))
        object.__setattr__(self, "offset", _vec("offset", self.offset, 2))
        if (self.left is None) != (self.right is None):
            raise RobotSpecError("foot: give both [foot.left] and [foot.right], or neither")
        if self.left is not None and self.right is not None:
            common = self.left.intersection(self.right)
            given = (self.length, self.width, *self.offset)
            expected = (common.length, common.width, *common.offset)
            if any(abs(a - b) > 1e-12 for a, b in zip(given, expected, strict=True)):
                raise RobotSpecError(
                    f"foot: length, width, offset {given} must be the intersection of the "
                    f"left and right rectangles, {expected} (use FootSpec.of_sides)"
                )

    @classmethod
    def of_sides(
        cls,
        left: FootRectangle,
        right: FootRectangle,
        collision: FootCollision | None = None,
        *,
        left_collision: FootCollision | None = None,
        right_collision: FootCollision | None = None,
    ) -> FootSpec:
        """A foot spec with a rectangle (and optionally a collision shape) per foot.

        Raises:
            RobotSpecError: The rectangles do not overlap, or a foot has no
                collision shape (neither ``collision`` nor its own).
        """
        if collision is None:
            if left_collision is None or right_collision is None:
                raise RobotSpecError(
                    "foot.collision: missing (give [foot.collision], or both "
                    "[foot.left.collision] and [foot.right.collision])"
                )
            collision = left_collision
        common = left.intersection(right)
        return cls(
            common.length,
            common.width,
            collision,
            common.offset,
            left=left,
            right=right,
            left_collision=left_collision,
            right_collision=right_collision,
        )

    @property
    def per_foot(self) -> bool:
        """Whether each foot has its own rectangle."""
        return self.left is not None

    @property
    def common(self) -> FootRectangle:
        """The rectangle inside both feet (the one rectangle when not per foot)."""
        return FootRectangle(self.length, self.width, self.offset)

    def rectangle(self, side: str) -> FootRectangle:
        """The support rectangle of the ``"left"`` or ``"right"`` sole."""
        return _of_side(side, self.left, self.right) or self.common

    @property
    def rectangles(self) -> tuple[FootRectangle, FootRectangle]:
        """``(left, right)`` rectangles, the order of the plants' ``T_world_soles``."""
        return self.rectangle("left"), self.rectangle("right")

    def collision_of(self, side: str) -> FootCollision:
        """The collision shape of the ``"left"`` or ``"right"`` foot."""
        return _of_side(side, self.left_collision, self.right_collision) or self.collision

    @property
    def planner_rectangle(self) -> FootRectangle:
        """What a planner or contact that takes one rectangle centred on the sole
        frame for both feet gets: the largest such rectangle inside both feet's
        (:meth:`FootRectangle.centred` of :attr:`common`)."""
        return self.common.centred()


#: Longest single or double support a gait may ask for [s] (bounds a walk's size).
MAX_PHASE_DURATION = 5.0
#: Largest trunk pitch a gait may ask for [rad].
MAX_TRUNK_PITCH = math.pi / 4.0
#: Most rows of a spec's ``[[walking.gait_by_speed]]`` table.
MAX_GAIT_SPEEDS = 50


def _phase_duration(name: str, value: Any) -> float | None:
    """A support duration [s] in (0, :data:`MAX_PHASE_DURATION`], or None."""
    if value is None:
        return None
    duration = positive(name, value)
    if duration > MAX_PHASE_DURATION:
        raise InvalidParameterError(name, value, f"must be <= {MAX_PHASE_DURATION} s")
    return duration


@dataclass(frozen=True)
class SpeedGait:
    """The gait timing of a speed: one row of the spec's ``[[walking.gait_by_speed]]``.

    Attributes:
        speed: The row serves velocity commands up to this planar speed [m/s].
        single_support_duration: Duration of a single support [s].
        double_support_duration: Duration of a double support between two
            steps [s]; None: the spec's, else the rule's (half a single support).
        swing_height: Apex height of the swing sole [m]; None: the spec's or the rule's.
        com_height: CoM height of the walk [m] (the LIPM's ``z_c``; a lower CoM
            lengthens the reach of the legs); None: the spec's ``walking.com_height``.
    """

    speed: float
    single_support_duration: float
    double_support_duration: float | None = None
    swing_height: float | None = None
    com_height: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed", positive("speed", self.speed))
        for name in ("single_support_duration", "double_support_duration"):
            object.__setattr__(self, name, _phase_duration(name, getattr(self, name)))
        for name in ("swing_height", "com_height"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, positive(name, getattr(self, name)))


@dataclass(frozen=True)
class GaitSpec:
    """The gait of a robot's walks, as its spec's ``[walking]`` table gives it.

    Every field is optional: None takes the default the walk derives from the
    robot (:func:`udewalk.experiments.walk_tuning.default_tuning`: durations
    scaled by the pendulum's time constant, the feet at their initial spacing,
    the swing apex at 6 % of the CoM height).

    Attributes:
        single_support_duration: Duration of a single support [s]; default
            ``2.5 / omega`` rounded to 10 ms.
        double_support_duration: Duration of a double support between two steps
            [s]; default half a single support.
        startend_double_support_duration: Duration of the first and the last
            double supports [s]; default one and a half single supports.
        feet_spacing: Lateral distance between the sole centres, the step width
            [m]; default the initial posture's, widened to keep 1 cm between
            the soles grown by PlaCo's 1 cm overlap margin.
        swing_height: Apex height of the swing sole above the floor [m];
            default 6 % of the CoM height.
        trunk_pitch: Trunk pitch during the walk [rad], forward positive;
            default 0.
        max_lateral_step: Largest lateral step offset [m]; default 0.05.
        zmp_margin: Distance the planned ZMP keeps from the sole's edges [m];
            default 20 % of the narrower sole dimension.
        max_step_turn: Largest yaw change between successive footsteps [rad]
            (a velocity command's turn per step); default 0.3.
        gait_by_speed: Gait timing per commanded speed (``[[walking.gait_by_speed]]``
            rows, sorted by speed); a velocity-command walk takes the first row
            whose speed is at least its fastest command's; a faster command is
            clamped to the last row's speed (the fastest gait measured feasible),
            unless the walk overrides the gait timing (then only a warning).
            Not one of :meth:`fields` (not a number).

    Raises:
        InvalidParameterError: A value out of its range (named with its value).
    """

    single_support_duration: float | None = None
    double_support_duration: float | None = None
    startend_double_support_duration: float | None = None
    feet_spacing: float | None = None
    swing_height: float | None = None
    trunk_pitch: float | None = None
    max_lateral_step: float | None = None
    zmp_margin: float | None = None
    max_step_turn: float | None = None
    gait_by_speed: tuple[SpeedGait, ...] = ()

    def __post_init__(self) -> None:
        rows = tuple(self.gait_by_speed)
        if len(rows) > MAX_GAIT_SPEEDS or not all(isinstance(r, SpeedGait) for r in rows):
            raise InvalidParameterError(
                "gait_by_speed", rows, f"must be at most {MAX_GAIT_SPEEDS} SpeedGait rows"
            )
        object.__setattr__(self, "gait_by_speed", tuple(sorted(rows, key=lambda r: r.speed)))
        for name, value in self.given().items():
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InvalidParameterError(name, value, "must be a number")
        for name in (
            "single_support_duration",
            "double_support_duration",
            "startend_double_support_duration",
        ):
            object.__setattr__(self, name, _phase_duration(name, getattr(self, name)))
        for name in ("feet_spacing", "swing_height"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, positive(name, getattr(self, name)))
        for name in ("max_lateral_step", "zmp_margin", "max_step_turn"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, non_negative(name, getattr(self, name)))
        if self.trunk_pitch is not None:
            pitch = finite("trunk_pitch", self.trunk_pitch)
            if abs(pitch) >= MAX_TRUNK_PITCH:
                raise InvalidParameterError(
                    "trunk_pitch", self.trunk_pitch, f"must be within +-{MAX_TRUNK_PITCH:.4f} rad"
                )
            object.__setattr__(self, "trunk_pitch", pitch)

    @classmethod
    def fields(cls) -> tuple[str, ...]:
        """Names of the gait parameters (numbers), in their documented order."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.name != "gait_by_speed")

    def gait_for_speed(self, speed: float) -> SpeedGait | None:
        """The :attr:`gait_by_speed` row serving ``speed`` [m/s] (None without rows)."""
        v = non_negative("speed", speed)
        for row in self.gait_by_speed:
            if row.speed >= v - 1e-12:
                return row
        return self.gait_by_speed[-1] if self.gait_by_speed else None

    def given(self) -> dict[str, float]:
        """The fields that are set (not None), by name."""
        return {name: value for name in self.fields() if (value := getattr(self, name)) is not None}

    def merged(self, overrides: GaitSpec) -> GaitOverrides:
        """This gait with the fields ``overrides`` sets replaced."""
        values: dict[str, Any] = {**self.given(), **overrides.given()}
        return GaitOverrides(**values)


@dataclass(frozen=True)
class GaitOverrides(GaitSpec):
    """A gait for one experiment: the :class:`GaitSpec` fields plus the spec's own
    CoM height and step-length limit, each None to keep the robot's.

    Attributes:
        com_height: CoM height of the walk [m] (the LIPM's ``z_c``); default the
            spec's ``walking.com_height``.
        max_step_length: Longest step a user may ask for [m]; default the spec's
            ``walking.max_step_length``.
    """

    com_height: float | None = None
    max_step_length: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("com_height", "max_step_length"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, positive(name, getattr(self, name)))

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], where: str = "gait") -> GaitOverrides:
        """Build from a parsed TOML table, refusing unknown keys.

        Raises:
            InvalidParameterError: An unknown key (named ``where.key``) or a bad value.
        """
        known = cls.fields()
        for key in data:
            if key not in known:
                raise InvalidParameterError(
                    f"{where}.{key}", data[key], f"unknown gait parameter; known: {list(known)}"
                )
        return cls(**dict(data))


@dataclass(frozen=True)
class SteppingSpec:
    """The spec's optional ``[stepping]`` table: the robot's own reactive-stepping
    fields (:func:`udewalk.walking.stepping.default_adjuster_config`).

    Attributes:
        min_step_duration: Shortest swing of a recovery step [s]; None: the step
            adjuster's default (0.3 s). While a standing robot's swing foot is in the
            air the ZMP sits on the stance sole and the capture point runs sideways
            away from it as ``e^{omega T}``; a short-legged robot can swing faster.
    """

    min_step_duration: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "min_step_duration", _phase_duration("min_step_duration", self.min_step_duration)
        )

    def given(self) -> dict[str, float]:
        """The fields that are set (not None), by name."""
        return {
            f.name: value
            for f in dataclasses.fields(self)
            if (value := getattr(self, f.name)) is not None
        }


@dataclass(frozen=True)
class RobotSpec:
    """Everything udewalk needs to know about one humanoid besides its URDF.

    Attributes:
        name: Short name (the spec file's stem for specs in ``robots/``).
        urdf: Where the URDF comes from.
        left_foot: Left sole frame (sole centre, z up, x forward).
        right_foot: Right sole frame.
        trunk: Trunk frame (x forward, z up).
        foot: Foot rectangles and collision shapes (one for both feet, or one per foot).
        com_height: Nominal CoM height above the soles [m], the LIPM's ``z_c``;
            NaN with ``com_height_auto`` until the loader measures it.
        max_step_length: Longest step a user may ask for [m].
        initial_posture: ``(joint name, angle [rad])`` pairs; joints not listed
            start at 0 (or at the middle of their range if 0 is outside it).
        gait: Gait parameters of the ``[walking]`` table (None fields take the
            walk's defaults).
        stepping: Reactive-stepping fields of the optional ``[stepping]`` table.
        description: One line for humans.
        source: The spec file, or None for a spec built in code.
        com_height_auto: ``walking.com_height = "auto"``: the loader's
            :class:`~udewalk.robots.Robot` carries this spec with ``com_height``
            set to the CoM height it measures at the initial posture.
    """

    name: str
    urdf: UrdfSource
    left_foot: FrameSpec
    right_foot: FrameSpec
    trunk: FrameSpec
    foot: FootSpec
    com_height: float
    max_step_length: float
    initial_posture: tuple[tuple[str, float], ...] = ()
    gait: GaitSpec = GaitSpec()
    stepping: SteppingSpec = SteppingSpec()
    description: str = ""
    source: Path | None = None
    com_height_auto: bool = False

    def __post_init__(self) -> None:
        if not self.name:
            raise RobotSpecError("name: must be a non-empty string")
        if not (self.com_height_auto and math.isnan(self.com_height)):
            object.__setattr__(self, "com_height", _positive("walking.com_height", self.com_height))
        object.__setattr__(
            self, "max_step_length", _positive("walking.max_step_length", self.max_step_length)
        )
        if not isinstance(self.gait, GaitSpec) or isinstance(self.gait, GaitOverrides):
            raise RobotSpecError(f"gait: expected a GaitSpec, got {self.gait!r}")
        names = [joint for joint, _ in self.initial_posture]
        if len(set(names)) != len(names):
            raise RobotSpecError(f"initial_posture: repeated joint names in {names}")
        posture = tuple(
            (joint, _finite(f"initial_posture.{joint}", angle))
            for joint, angle in self.initial_posture
        )
        object.__setattr__(self, "initial_posture", posture)

    @property
    def frames(self) -> dict[str, FrameSpec]:
        """The three frames by the name they get in the generated URDF."""
        return {"left_foot": self.left_foot, "right_foot": self.right_foot, "trunk": self.trunk}

    @property
    def posture(self) -> dict[str, float]:
        """The initial posture as a ``{joint name: angle [rad]}`` dict (a copy)."""
        return dict(self.initial_posture)

    @classmethod
    def from_toml(cls, path: Path | str) -> RobotSpec:
        """Read and validate a spec file.

        Raises:
            RobotSpecError: The file is missing, is not TOML, or a field is missing
                or bad; the message names the file and the field.
        """
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise RobotSpecError(f"{path}: spec file not found") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise RobotSpecError(f"{path}: cannot read spec file: {exc}") from None
        except tomllib.TOMLDecodeError as exc:
            raise RobotSpecError(f"{path}: not valid TOML: {exc}") from None
        try:
            return cls.from_dict(data, base_dir=path.parent, source=path)
        except RobotSpecError as exc:
            raise RobotSpecError(f"{path}: {exc}") from None

    @classmethod
    def from_dict(
        cls, data: Mapping[str, Any], base_dir: Path | None = None, source: Path | None = None
    ) -> RobotSpec:
        """Build a spec from the parsed TOML tables (``file`` paths relative to ``base_dir``).

        Raises:
            RobotSpecError: A field is missing or bad; the message names the field.
        """
        fields = _Table(data, "")
        urdf = fields.table("urdf")
        erd = urdf.optional("example_robot_data", str)
        file = urdf.optional("file", str)
        urdf.reject_unknown()
        file_path = None
        if file is not None:
            file_path = Path(file)
            if not file_path.is_absolute():
                file_path = (base_dir or Path.cwd()) / file_path
        source_urdf = UrdfSource(example_robot_data=erd, file=file_path)
        frames = fields.table("frames")
        frame_specs = {}
        for frame in FRAME_NAMES:
            table = frames.table(frame)
            frame_specs[frame] = _build(
                FrameSpec,
                table.path,
                parent=table.required("parent", str),
                xyz=table.required("xyz", list),
                rpy=table.optional("rpy", list) or (0.0, 0.0, 0.0),
            )
            table.reject_unknown()
        frames.reject_unknown(f"expected only the frames {', '.join(FRAME_NAMES)}")
        foot = _foot(fields.table("foot"))
        walking = fields.table("walking")
        com_height = walking.required("com_height", (int, float, str))
        com_height_auto = isinstance(com_height, str)
        if com_height_auto and com_height != "auto":
            raise RobotSpecError(
                f'walking.com_height: expected a number or "auto", got {com_height!r}'
            )
        max_step_length = walking.required("max_step_length", (int, float))
        gait = _gait(walking)
        walking.reject_unknown()
        stepping = SteppingSpec()
        if "stepping" in fields.data:
            table = fields.table("stepping")
            try:
                stepping = SteppingSpec(
                    min_step_duration=table.optional("min_step_duration", (int, float))
                )
            except InvalidParameterError as exc:
                raise RobotSpecError(
                    f"stepping.{exc.name}: {exc.reason}, got {exc.value!r}"
                ) from None
            table.reject_unknown()
        posture = fields.optional("initial_posture", dict) or {}
        name = fields.required("name", str)
        description = fields.optional("description", str) or ""
        fields.reject_unknown()
        return _build(
            cls,
            "",
            name=name,
            description=description,
            urdf=source_urdf,
            left_foot=frame_specs["left_foot"],
            right_foot=frame_specs["right_foot"],
            trunk=frame_specs["trunk"],
            foot=foot,
            com_height=math.nan if com_height_auto else com_height,
            com_height_auto=com_height_auto,
            max_step_length=max_step_length,
            gait=gait,
            stepping=stepping,
            initial_posture=tuple(
                (joint, _number(f"initial_posture.{joint}", angle))
                for joint, angle in posture.items()
            ),
            source=source,
        )


def _of_side(side: str, left: Any, right: Any) -> Any:
    """``left`` or ``right`` by the side's name."""
    if side not in ("left", "right"):
        raise InvalidParameterError("side", side, "must be 'left' or 'right'")
    return left if side == "left" else right


def _gait(walking: _Table) -> GaitSpec:
    """The optional gait fields of the ``[walking]`` table."""
    values = {
        name: value
        for name in GaitSpec.fields()
        if (value := walking.optional(name, (int, float))) is not None
    }
    rows = walking.optional("gait_by_speed", list) or []
    speeds = []
    for i, row in enumerate(rows):
        table = _Table(row if isinstance(row, dict) else {}, f"walking.gait_by_speed[{i}]")
        if not isinstance(row, dict):
            raise RobotSpecError(f"{table.path}: expected a table, got {row!r}")
        values_i = {
            name: value
            for name in ("speed", "single_support_duration")
            if (value := table.required(name, (int, float))) is not None
        }
        for name in ("double_support_duration", "swing_height", "com_height"):
            if (value := table.optional(name, (int, float))) is not None:
                values_i[name] = value
        table.reject_unknown()
        try:
            speeds.append(SpeedGait(**values_i))
        except InvalidParameterError as exc:
            raise RobotSpecError(
                f"{table.path}.{exc.name}: {exc.reason}, got {exc.value!r}"
            ) from None
    try:
        return GaitSpec(**values, gait_by_speed=tuple(speeds))
    except InvalidParameterError as exc:
        raise RobotSpecError(f"walking.{exc.name}: {exc.reason}, got {exc.value!r}") from None


def _foot(table: _Table) -> FootSpec:
    """``[foot]``: one rectangle for both feet, or ``[foot.left]`` and ``[foot.right]``."""
    sides = [side for side in ("left", "right") if side in table.data]
    if not sides:
        foot = _build(
            FootSpec,
            "foot",
            length=table.required("length", (int, float)),
            width=table.required("width", (int, float)),
            offset=table.optional("offset", list) or (0.0, 0.0),
            collision=_collision(table.table("collision")),
        )
        table.reject_unknown("per-foot rectangles go in [foot.left] and [foot.right]")
        return foot
    for key in ("length", "width", "offset"):
        if key in table.data:
            raise RobotSpecError(
                f"foot.{key}: give the rectangle either in [foot] (both feet) or in "
                "[foot.left] and [foot.right] (each foot), not both"
            )
    if len(sides) == 1:
        missing = "right" if sides == ["left"] else "left"
        raise RobotSpecError(f"foot.{missing}: missing table [foot.{missing}] (per-foot form)")
    rectangles: dict[str, FootRectangle] = {}
    collisions: dict[str, FootCollision | None] = {}
    for side in ("left", "right"):
        own = table.table(side)
        rectangles[side] = _build(
            FootRectangle,
            own.path,
            length=own.required("length", (int, float)),
            width=own.required("width", (int, float)),
            offset=own.optional("offset", list) or (0.0, 0.0),
        )
        collisions[side] = _collision(own.table("collision")) if "collision" in own.data else None
        own.reject_unknown()
    shared = _collision(table.table("collision")) if "collision" in table.data else None
    table.reject_unknown("expected left, right and collision")
    return FootSpec.of_sides(
        rectangles["left"],
        rectangles["right"],
        shared,
        left_collision=collisions["left"],
        right_collision=collisions["right"],
    )


def _collision(table: _Table) -> FootCollision:
    shape = table.required("shape", str)
    collision: FootCollision
    if shape == "box":
        collision = _build(
            BoxCollision,
            table.path,
            size=table.required("size", list),
            offset=table.optional("offset", list) or (0.0, 0.0, 0.0),
        )
    elif shape == "spheres":
        collision = _build(
            SpheresCollision,
            table.path,
            radius=table.required("radius", (int, float)),
            centers=tuple(table.required("centers", list)),
        )
    else:
        raise RobotSpecError(f"{table.path}.shape: must be 'box' or 'spheres', got {shape!r}")
    table.reject_unknown(f"not used by shape = {shape!r}")
    return collision


class _Table:
    """A TOML table that names its fields in errors (``foot.collision.size``)."""

    def __init__(self, data: Mapping[str, Any], path: str) -> None:
        self.data = data
        self.path = path
        self.read: set[str] = set()

    def reject_unknown(self, hint: str = "") -> None:
        """Raise on a key nothing has read (a typo would otherwise be ignored)."""
        unknown = sorted(set(self.data) - self.read)
        if unknown:
            where = self.path or "top level"
            raise RobotSpecError(
                f"{self._name(unknown[0])}: unknown field in {where}"
                + (f" ({hint})" if hint else "")
            )

    def _name(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def required(self, key: str, kind: type | tuple[type, ...]) -> Any:
        if key not in self.data:
            raise RobotSpecError(f"{self._name(key)}: missing field")
        return self._check(key, kind)

    def optional(self, key: str, kind: type | tuple[type, ...]) -> Any:
        return self._check(key, kind) if key in self.data else None

    def table(self, key: str) -> _Table:
        if key not in self.data:
            raise RobotSpecError(f"{self._name(key)}: missing table [{self._name(key)}]")
        return _Table(self._check(key, dict), self._name(key))

    def _check(self, key: str, kind: type | tuple[type, ...]) -> Any:
        self.read.add(key)
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, kind):
            names = (
                kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
            )
            raise RobotSpecError(f"{self._name(key)}: expected {names}, got {value!r}")
        return value


def _build(cls: Any, path: str, **kwargs: Any) -> Any:
    """``cls(**kwargs)``, prefixing a field error with the table it came from."""
    try:
        return cls(**kwargs)
    except RobotSpecError as exc:
        message = str(exc)
        if path and not message.startswith(path):
            message = f"{path}.{message}"
        raise RobotSpecError(message) from None


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise RobotSpecError(f"{name}: expected a number, got {value!r}")
    return float(value)


def _finite(name: str, value: Any) -> float:
    x = _number(name, value)
    if not math.isfinite(x):
        raise RobotSpecError(f"{name}: must be finite, got {value!r}")
    return x


def _positive(name: str, value: Any) -> float:
    x = _finite(name, value)
    if x <= 0.0:
        raise RobotSpecError(f"{name}: must be > 0, got {value!r}")
    return x


def _vec(name: str, value: Any, n: int) -> Any:
    if not isinstance(value, list | tuple) or len(value) != n:
        raise RobotSpecError(f"{name}: expected a list of {n} numbers, got {value!r}")
    return tuple(_finite(name, x) for x in value)
