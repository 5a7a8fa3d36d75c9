"""Walk experiment files: the settings of one ``udewalk walk`` in a TOML file.

``udewalk walk --config my_walk.toml`` reads such a file; flags given on the
command line replace its values (``--push`` flags replace its ``pushes``). Every
key is optional, and unknown keys are errors:

.. code-block:: toml

    robot = "my_bot.toml"          # a shipped robot's name, or a spec file's path
                                   # (relative to this file's folder)
    controller = "ude-sfc"         # or "sfc"
    plant = "lipm"                 # or "mujoco"
    steps = 10
    step_length = 0.08             # [m]; default 2/3 of the robot's limit
    settling_time = 0.3            # [s] CoM error settling time; default scaled by the LIPM
    damping_ratio = 1.0
    filter_time_constant = 0.005   # [s] UDE filter
    footstep_planner = "repetitive"  # or "naive"
    pushes = ["t=2.0,fy=5,duration=0.2"]  # as `--push`

    [[command]]                    # velocity commands instead of step_length (as
    t = 0.0                        # `--command`): each held from t [s] on
    vx = 0.2                       # [m/s] forward
    [[command]]
    t = 5.0
    yaw_rate = 0.2                 # [rad/s]; vy [m/s] to the left

    [gait]                         # any of these; the robot's spec and its defaults otherwise
    single_support_duration = 0.5  # [s]
    double_support_duration = 0.25 # [s] between two steps
    startend_double_support_duration = 0.75  # [s] first and last
    feet_spacing = 0.1             # [m] step width, sole centre to sole centre
    swing_height = 0.02            # [m] swing sole apex above the floor
    trunk_pitch = 0.0              # [rad]
    max_lateral_step = 0.05        # [m]
    zmp_margin = 0.01              # [m] planned ZMP to the sole's edges
    com_height = 0.35              # [m] CoM height of the walk
    max_step_length = 0.1          # [m] longest step allowed

The ``[gait]`` keys are those of :class:`~udewalk.robots.spec.GaitOverrides`,
the same as a robot spec's ``[walking]`` table.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from udewalk.errors import InvalidParameterError
from udewalk.experiments.walk import WalkConfig, is_spec_path
from udewalk.planning.steering import CommandSchedule
from udewalk.plants.push import Push
from udewalk.robots.spec import GaitOverrides

#: Top-level keys of a walk file besides ``pushes`` and the ``[gait]`` table.
WALK_FILE_SETTINGS = (
    "robot",
    "controller",
    "plant",
    "steps",
    "step_length",
    "settling_time",
    "damping_ratio",
    "filter_time_constant",
    "footstep_planner",
)


def read_walk_file(path: str | Path) -> dict[str, Any]:
    """The :class:`WalkConfig` keyword arguments a walk file sets.

    Raises:
        InvalidParameterError: The file cannot be read or is not TOML (named
            ``config``), an unknown key or a bad ``pushes``/``gait`` entry (named
            by its key).
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidParameterError("config", str(path), f"cannot read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InvalidParameterError("config", str(path), f"not valid TOML: {exc}") from None
    known = (*WALK_FILE_SETTINGS, "pushes", "gait", "command")
    for key in data:
        if key not in known:
            raise InvalidParameterError(
                key, data[key], f"unknown key of walk file {path}; known: {list(known)}"
            )
    kwargs: dict[str, Any] = {key: data[key] for key in WALK_FILE_SETTINGS if key in data}
    robot = kwargs.get("robot")
    if isinstance(robot, str) and is_spec_path(robot) and not Path(robot).is_absolute():
        kwargs["robot"] = str(path.parent / robot)
    if "pushes" in data:
        pushes = data["pushes"]
        if not isinstance(pushes, list) or not all(isinstance(p, str) for p in pushes):
            raise InvalidParameterError(
                "pushes", pushes, 'must be a list of push strings like "t=2.0,fy=30"'
            )
        kwargs["pushes"] = tuple(Push.parse(text) for text in pushes)
    if "command" in data:
        kwargs["command"] = CommandSchedule.from_mapping({"command": data["command"]})
    if "gait" in data:
        gait = data["gait"]
        if not isinstance(gait, dict):
            raise InvalidParameterError("gait", gait, "must be a table [gait]")
        kwargs["gait"] = GaitOverrides.from_mapping(gait)
    return kwargs


def walk_config(
    config_file: str | Path | None = None,
    *,
    gait: GaitOverrides | None = None,
    pushes: tuple[Push, ...] = (),
    **settings: Any,
) -> WalkConfig:
    """A walk's configuration: the file's values, replaced by those given here.

    Args:
        config_file: A walk file (None: none).
        gait: Gait parameters replacing the file's, field by field.
        pushes: Pushes replacing the file's when not empty.
        **settings: Other :class:`WalkConfig` fields; None means "not given".

    Raises:
        InvalidParameterError: A bad file or value, or no robot at all.
    """
    kwargs = read_walk_file(config_file) if config_file is not None else {}
    kwargs.update({key: value for key, value in settings.items() if value is not None})
    if pushes:
        kwargs["pushes"] = tuple(pushes)
    if gait is not None:
        kwargs["gait"] = kwargs.get("gait", GaitOverrides()).merged(gait)
    if kwargs.get("robot") is None:
        raise InvalidParameterError(
            "robot", None, "give --robot or a walk file with `robot = ...` (name or spec path)"
        )
    return WalkConfig(**kwargs)
